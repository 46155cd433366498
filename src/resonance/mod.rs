//! Bar resonances: location, pendulum coefficients, half-width and libration period
//! (paper `sec:mathe_background`, docs/design.md 2.2).

pub mod pendulum;

pub use pendulum::Pendulum;

use crate::galaxy::{AnalyticBar, CoredLogHalo};
use crate::math::roots::bisect;
use std::f64::consts::{PI, SQRT_2};

/// The resonance n_phi Omega + n_r kappa = n_phi Omega_p (n_z = 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ResonanceOrder {
    pub n_r: i32,
    pub n_phi: i32,
}

impl ResonanceOrder {
    pub const COROTATION: Self = Self { n_r: 0, n_phi: 2 };

    /// n_phi + sqrt(2) n_r, the flat-curve factor in alpha and r_res.
    fn flat_factor(&self) -> f64 {
        self.n_phi as f64 + SQRT_2 * self.n_r as f64
    }
}

/// Why a resonance cannot be placed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ResonanceError {
    #[error("n_phi must be positive (got {0})")]
    NonPositiveAzimuthalOrder(i32),
    #[error(
        "the resonance (n_r = {n_r}, n_phi = {n_phi}) does not exist for pattern speed {pattern_speed} km/s/kpc: {reason}"
    )]
    DoesNotExist {
        n_r: i32,
        n_phi: i32,
        pattern_speed: f64,
        reason: String,
    },
}

/// Flat-rotation-curve resonance radius, paper eq. `eq:res_radius`:
/// r_res = (v0/Omega_p)(1 + sqrt(2) n_r/n_phi), kpc. Negative or zero means no resonance.
pub fn flat_curve_radius(order: ResonanceOrder, v0: f64, pattern_speed: f64) -> f64 {
    v0 / pattern_speed * order.flat_factor() / order.n_phi as f64
}

/// The exact root of n_phi Omega(R) + n_r kappa(R) = n_phi Omega_p in the cored halo, kpc.
/// Where several roots exist (n_r < 0 in a cored halo), the one nearest the flat-curve radius.
pub fn exact_radius(
    order: ResonanceOrder,
    halo: &CoredLogHalo,
    pattern_speed: f64,
) -> Result<f64, ResonanceError> {
    let no = |reason: String| ResonanceError::DoesNotExist {
        n_r: order.n_r,
        n_phi: order.n_phi,
        pattern_speed,
        reason,
    };
    if order.n_phi <= 0 {
        return Err(ResonanceError::NonPositiveAzimuthalOrder(order.n_phi));
    }
    let (nr, nphi) = (order.n_r as f64, order.n_phi as f64);
    let g = |r: f64| {
        nphi * halo.angular_frequency(r) + nr * halo.epicyclic_frequency(r) - nphi * pattern_speed
    };
    // Sample g on a log grid from well inside the core to far out, and take the sign change
    // nearest the flat-curve guess.
    let guess = flat_curve_radius(order, halo.v0, pattern_speed);
    let (lo, hi) = (
        1e-4 * halo.r_core.max(1e-6),
        1e4 * (halo.v0 / pattern_speed).max(halo.r_core),
    );
    let n = 4000;
    let grid: Vec<f64> = (0..=n)
        .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
        .collect();
    let mut best: Option<f64> = None;
    for w in grid.windows(2) {
        if g(w[0]).signum() != g(w[1]).signum()
            && let Some(root) = bisect(g, w[0], w[1])
            && best.is_none_or(|b| (root - guess).abs() < (b - guess).abs())
        {
            best = Some(root);
        }
    }
    best.ok_or_else(|| {
        no(format!(
            "n_phi Omega + n_r kappa never equals n_phi Omega_p between {lo:.1e} and {hi:.1e} kpc"
        ))
    })
}

/// A resonance with its pendulum coefficients. Radii kpc, speeds km/s, actions kpc km/s,
/// `alpha` in kpc^-2 (negative), `epsilon` in (km/s)^2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resonance {
    pub order: ResonanceOrder,
    /// r_res, the flat-curve form (eq. `eq:res_radius`): the radius every analytic result uses.
    pub radius: f64,
    /// The exact root in the cored halo, reported beside `radius`.
    pub radius_exact: f64,
    /// v_c(r_res) in the halo, km/s.
    pub circular_velocity: f64,
    /// L_z = r_res v_c(r_res), kpc km/s.
    pub angular_momentum: f64,
    /// alpha = -n_phi (n_phi + sqrt 2 n_r) v0^2 / L_z^2 (eq. `alpha`), kpc^-2.
    pub alpha: f64,
    /// epsilon = |Phi_b(r_res)| (eq. `eq:epsilon`), (km/s)^2.
    pub epsilon: f64,
}

impl Resonance {
    /// The resonance `order` of the analytic `bar` in `halo`.
    pub fn new(
        order: ResonanceOrder,
        halo: &CoredLogHalo,
        bar: &AnalyticBar,
    ) -> Result<Self, ResonanceError> {
        let radius_exact = exact_radius(order, halo, bar.pattern_speed)?;
        let radius = flat_curve_radius(order, halo.v0, bar.pattern_speed);
        if radius <= 0.0 {
            return Err(ResonanceError::DoesNotExist {
                n_r: order.n_r,
                n_phi: order.n_phi,
                pattern_speed: bar.pattern_speed,
                reason: format!(
                    "the flat-curve radius (v0/Omega_p)(1 + sqrt2 n_r/n_phi) = {radius:.3} kpc is not positive"
                ),
            });
        }
        Ok(Self::from_parts(
            order,
            halo,
            radius,
            radius_exact,
            bar.radial_amplitude(radius).abs(),
        ))
    }

    /// A resonance at `radius` with a given bar amplitude `epsilon`, for bars other than the
    /// analytic one (e.g. epsilon from the m = 2 component of a Ferrers bar).
    pub fn from_parts(
        order: ResonanceOrder,
        halo: &CoredLogHalo,
        radius: f64,
        radius_exact: f64,
        epsilon: f64,
    ) -> Self {
        let circular_velocity = halo.circular_velocity(radius);
        let angular_momentum = radius * circular_velocity;
        let alpha = -(order.n_phi as f64) * order.flat_factor() * halo.v0 * halo.v0
            / (angular_momentum * angular_momentum);
        Self {
            order,
            radius,
            radius_exact,
            circular_velocity,
            angular_momentum,
            alpha,
            epsilon,
        }
    }

    /// I_res = L_z / n_phi, kpc km/s.
    pub fn slow_action(&self) -> f64 {
        self.angular_momentum / self.order.n_phi as f64
    }

    /// Delta I_half = sqrt(4 epsilon / |alpha|), kpc km/s: the pendulum's
    /// ([`Pendulum::half_width`]).
    pub fn half_width(&self) -> f64 {
        self.pendulum().half_width()
    }

    /// omega_lib = sqrt(|alpha epsilon|), small-amplitude libration frequency, per internal time:
    /// the pendulum's ([`Pendulum::small_oscillation_frequency`]).
    pub fn libration_frequency(&self) -> f64 {
        self.pendulum().small_oscillation_frequency()
    }

    /// tau_lib = 2 pi / sqrt(|alpha epsilon|), internal time.
    pub fn libration_period(&self) -> f64 {
        2.0 * PI / self.libration_frequency()
    }

    /// Delta I = (r_res / n_phi) Delta v_phi, the slow-action kick of an azimuthal velocity kick (km/s).
    pub fn slow_action_kick(&self, delta_v_phi: f64) -> f64 {
        self.radius / self.order.n_phi as f64 * delta_v_phi
    }

    /// The pendulum H = |alpha| x^2/2 - epsilon cos(theta), x = I - I_res.
    pub fn pendulum(&self) -> Pendulum {
        Pendulum::new(self.alpha.abs(), self.epsilon)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::galaxy::BarNormalisation;

    fn corotation(pattern_speed: f64) -> Resonance {
        let halo = CoredLogHalo::new(230.0, 0.1);
        let bar = AnalyticBar::new(
            0.02,
            1.6,
            pattern_speed,
            BarNormalisation::Corotation,
            &halo,
        );
        Resonance::new(ResonanceOrder::COROTATION, &halo, &bar).unwrap()
    }

    #[test]
    fn fiducial_corotation_matches_hand_values() {
        let res = corotation(35.0);
        assert!((res.radius - 230.0 / 35.0).abs() < 1e-12);
        // exact root: R^2 + r_core^2 = (v0/Omega_p)^2
        assert!((res.radius_exact - ((230.0f64 / 35.0).powi(2) - 0.01).sqrt()).abs() < 1e-9);
        assert!((res.epsilon - 529.0).abs() < 1e-9);
        assert!((res.half_width() - (4.0 * res.epsilon / res.alpha.abs()).sqrt()).abs() < 1e-12);
        // tau_lib ~ 0.88 Gyr (paper, docs/design.md 2.6)
        let tau_gyr = crate::units::to_gyr(res.libration_period());
        assert!((tau_gyr - 0.88).abs() < 0.01, "{tau_gyr}");
    }

    #[test]
    fn impossible_resonances_are_refused() {
        let halo = CoredLogHalo::new(230.0, 0.1);
        let bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo);
        assert!(Resonance::new(ResonanceOrder { n_r: -2, n_phi: 2 }, &halo, &bar).is_err());
        assert!(Resonance::new(ResonanceOrder { n_r: 0, n_phi: 0 }, &halo, &bar).is_err());
        let fast = AnalyticBar::new(0.02, 1.6, 5000.0, BarNormalisation::Corotation, &halo);
        assert!(Resonance::new(ResonanceOrder::COROTATION, &halo, &fast).is_err());
    }
}
