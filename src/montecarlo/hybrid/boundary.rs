//! The weak/strong boundary b*(M, u) and its inverse u*(M, rho) (module docs of `hybrid`).

use crate::subhalo::KickFrame;
use crate::subhalo::response::ResponseEnvelope;
use crate::subhalo::{ProfileKind, SubhaloProfile};

/// The weak/strong boundary b*(M, u) and its inverse u*(M, rho) (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct WeakBoundary {
    pub kick: KickFrame,
    pub profile: SubhaloProfile,
    /// K = (r/n_phi) 2G, kpc (km/s)^2 / M_sun.
    pub kick_scale: f64,
    /// L, kpc km/s.
    pub limit: f64,
    /// r_res, kpc.
    pub radius: f64,
    /// b_max, kpc.
    pub max_impact_parameter: f64,
    /// x_p: h peaks at b_pk = x_p r_s.
    peak_x: f64,
    /// H_max: h_max = H_max / r_s (raised by 1e-9 relative).
    peak_shape: f64,
    /// With a calibrated response: the envelope E(M, b) >= R, the kicks' bound multiplied by
    /// sqrt(E) (module docs, "Calibrated response").
    response: Option<std::sync::Arc<ResponseEnvelope>>,
}

impl WeakBoundary {
    pub fn new(
        kick: KickFrame,
        profile: SubhaloProfile,
        kick_scale: f64,
        limit: f64,
        radius: f64,
        max_impact_parameter: f64,
    ) -> Self {
        let (peak_x, peak_shape) = match profile.kind {
            ProfileKind::Plummer => (1.0, 0.5),
            ProfileKind::Hernquist => {
                // golden section on H(x) = hernquist_shape(x, 1), unimodal (checked on a grid
                // in the tests), then a margin so that h_max is never underestimated
                let h = |x: f64| crate::subhalo::profile::hernquist_shape(x, 1.0);
                let (mut a, mut b) = (0.05_f64, 20.0_f64);
                let g = 0.5 * (5f64.sqrt() - 1.0);
                for _ in 0..200 {
                    let c = b - g * (b - a);
                    let d = a + g * (b - a);
                    if h(c) > h(d) {
                        b = d;
                    } else {
                        a = c;
                    }
                }
                let x = 0.5 * (a + b);
                (x, h(x) * (1.0 + 1e-9))
            }
        };
        Self {
            kick,
            profile,
            kick_scale,
            limit,
            radius,
            max_impact_parameter,
            peak_x,
            peak_shape,
            response: None,
        }
    }

    /// The same split for kicks scaled by sqrt(R) with R <= `envelope` (module docs,
    /// "Calibrated response"): |sqrt(R) Delta I| <= L on the weak set.
    pub fn with_response_envelope(mut self, envelope: ResponseEnvelope) -> Self {
        self.response = Some(std::sync::Arc::new(envelope));
        self
    }

    /// The response envelope, if the kicks are calibrated.
    pub fn response_envelope(&self) -> Option<&ResponseEnvelope> {
        self.response.as_deref()
    }

    fn shape(&self, b: f64, r_s: f64) -> f64 {
        self.profile.impulse_shape(b, r_s)
    }

    /// h_env(x) = sup_{y >= x} h(y), 1/kpc.
    fn shape_envelope(&self, x: f64, r_s: f64) -> f64 {
        if x <= self.peak_x * r_s {
            self.peak_shape / r_s
        } else {
            self.shape(x, r_s)
        }
    }

    /// A decreasing bound on ||Dg|| at |v| = rho, 1/kpc^2.
    fn lipschitz(&self, rho: f64, r_s: f64) -> f64 {
        match self.profile.kind {
            ProfileKind::Plummer => 1.0 / (rho * rho + r_s * r_s),
            ProfileKind::Hernquist => 2.0 / (rho * rho),
        }
    }

    /// T(b): |Delta I| <= (K M/u) T(b) for every geometry at |b| = b >= B0, 1/kpc.
    pub fn shape_bound(&self, b: f64, r_s: f64) -> f64 {
        match self.kick {
            KickFrame::FixedCentre => self.shape(b, r_s),
            KickFrame::GalacticCentre => {
                let r = self.radius;
                let sum = self.shape(b, r_s) + self.shape_envelope(b - r, r_s);
                sum.min(r * self.lipschitz(b - r, r_s))
            }
        }
    }

    /// B0(M), kpc: below it the weak set is u >= u0 only.
    pub fn inner_radius(&self, mass: f64) -> f64 {
        let r_s = self.profile.scale_radius(mass);
        let b_pk = self.peak_x * r_s;
        match self.kick {
            KickFrame::FixedCentre => b_pk,
            KickFrame::GalacticCentre => b_pk.max(2.0 * self.radius),
        }
    }

    /// u0(M), km/s: every encounter with u >= u0 is weak.
    pub fn all_weak_speed(&self, mass: f64) -> f64 {
        let h_max = self.peak_shape / self.profile.scale_radius(mass);
        let factor = match self.kick {
            KickFrame::FixedCentre => 1.0,
            KickFrame::GalacticCentre => 2.0,
        };
        match &self.response {
            None => self.kick_scale * mass * factor * h_max / self.limit,
            Some(env) => {
                self.kick_scale * mass * factor * h_max * env.bound(mass, 0.0).sqrt() / self.limit
            }
        }
    }

    /// b*(M, u), kpc (module docs): encounters with |b| > b* have |Delta I| <= L.
    pub fn radius(&self, mass: f64, u: f64) -> f64 {
        if u >= self.all_weak_speed(mass) {
            return 0.0;
        }
        let b_max = self.max_impact_parameter;
        let r_s = self.profile.scale_radius(mass);
        let b0 = self.inner_radius(mass);
        if b0 >= b_max {
            return b_max;
        }
        let c = self.limit * u / (self.kick_scale * mass);
        if let Some(env) = &self.response {
            return self.calibrated_radius(env, mass, r_s, b0, c);
        }
        if self.shape_bound(b0, r_s) <= c {
            return b0;
        }
        if self.shape_bound(b_max, r_s) > c {
            return b_max;
        }
        self.root_between(b0, b_max, r_s, c)
    }

    /// b*(M, u) with the response envelope E (module docs, "Calibrated response"): the
    /// smallest b >= B0 beyond which (K M/u) T(b) sqrt(E(M, b)) <= L. E is constant between
    /// its b nodes and T decreasing, so the segments between nodes are searched upwards and
    /// the root found in the first segment that holds one (closed form or bisection on T as
    /// without a response, against c / sqrt(E)). For u < u0 and B0 < b_max, with r_s(M), B0
    /// and c = L u/(K M) from [`Self::radius`].
    fn calibrated_radius(
        &self,
        env: &ResponseEnvelope,
        mass: f64,
        r_s: f64,
        b0: f64,
        c: f64,
    ) -> f64 {
        let b_max = self.max_impact_parameter;
        let i = env.mass_index(mass);
        let nodes = env.impact_parameters();
        let mut s = b0;
        loop {
            let e = nodes
                .iter()
                .copied()
                .find(|&b| b > s)
                .unwrap_or(b_max)
                .min(b_max);
            let c_seg = c / env.bound_at(i, s).sqrt();
            if self.shape_bound(s, r_s) <= c_seg {
                return s;
            }
            if self.shape_bound(e, r_s) > c_seg {
                if e >= b_max {
                    return b_max;
                }
                s = e;
                continue;
            }
            return self.root_between(s, e, r_s, c_seg);
        }
    }

    /// The b in (lo, hi] where T falls to c (T(lo) > c >= T(hi), T decreasing), rounded up:
    /// Plummer fixed centre in closed form, else bisection keeping the upper end.
    fn root_between(&self, lo: f64, hi: f64, r_s: f64, c: f64) -> f64 {
        if self.kick == KickFrame::FixedCentre && self.profile.kind == ProfileKind::Plummer {
            // b^2 c - b + r_s^2 c = 0, larger root; 1e-12 up against rounding
            let disc = (1.0 - 4.0 * r_s * r_s * c * c).max(0.0);
            return ((1.0 + disc.sqrt()) / (2.0 * c) * (1.0 + 1e-12)).clamp(lo, hi);
        }
        let (mut lo, mut hi) = (lo, hi);
        for _ in 0..64 {
            let mid = 0.5 * (lo + hi);
            if self.shape_bound(mid, r_s) > c {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-13 * hi {
                break;
            }
        }
        hi
    }

    /// u*(M, rho), km/s: an encounter at |b| = rho is weak iff u > u*.
    pub fn weak_speed(&self, mass: f64, rho: f64) -> f64 {
        let u0 = self.all_weak_speed(mass);
        if rho < self.inner_radius(mass) {
            return u0;
        }
        let r_s = self.profile.scale_radius(mass);
        let envelope = self
            .response
            .as_ref()
            .map_or(1.0, |env| env.bound(mass, rho).sqrt());
        (self.kick_scale * mass * self.shape_bound(rho, r_s) * envelope / self.limit).min(u0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hernquist_shape_is_unimodal_so_its_tail_root_is_the_boundary() {
        let b = WeakBoundary::new(
            KickFrame::FixedCentre,
            SubhaloProfile::hernquist(1.0),
            1.0,
            1.0,
            6.57,
            210.0,
        );
        let h = |x: f64| crate::subhalo::profile::hernquist_shape(x, 1.0);
        let mut prev = 0.0;
        let mut x = 1e-4;
        while x < 1e4 {
            let v = h(x);
            if x < b.peak_x * 0.999 {
                assert!(v >= prev, "rising part at {x}");
            } else if x > b.peak_x * 1.001 {
                assert!(v <= prev, "falling tail at {x}");
            }
            assert!(v <= b.peak_shape, "peak bound at {x}");
            prev = v;
            x *= 1.01;
        }
    }
}
