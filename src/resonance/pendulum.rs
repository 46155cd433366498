//! The resonance pendulum with the angle measured from the stable point (docs/design.md 2.2):
//! H(theta, x) = |alpha| x^2 / 2 - epsilon cos(theta), x = I - I_res. Trapped iff H < epsilon.

/// `stiffness` is |alpha| (kpc^-2), `epsilon` in (km/s)^2; x in kpc km/s; H in (km/s)^2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pendulum {
    pub stiffness: f64,
    pub epsilon: f64,
}

impl Pendulum {
    pub fn new(stiffness: f64, epsilon: f64) -> Self {
        Self { stiffness, epsilon }
    }

    /// H(theta, x) = |alpha| x^2/2 - epsilon cos(theta).
    pub fn energy(&self, theta: f64, x: f64) -> f64 {
        0.5 * self.stiffness * x * x - self.epsilon * theta.cos()
    }

    /// Inside the separatrix (librating): H < epsilon.
    pub fn is_trapped(&self, theta: f64, x: f64) -> bool {
        self.energy(theta, x) < self.epsilon
    }

    /// The upper separatrix branch x_sep(theta) = sqrt(4 epsilon/|alpha|) |cos(theta/2)|.
    pub fn separatrix(&self, theta: f64) -> f64 {
        self.half_width() * (0.5 * theta).cos().abs()
    }

    /// The momentum x >= 0 of the contour H(theta, x) = h at slow angle theta, from
    /// x^2 = 2 (h + epsilon cos theta)/|alpha|; None where the contour does not reach theta
    /// (x^2 < 0: a librating contour beyond its turning angle). The lower branch is -x.
    pub fn contour_momentum(&self, theta: f64, h: f64) -> Option<f64> {
        let x2 = 2.0 * (h + self.epsilon * theta.cos()) / self.stiffness;
        (x2 >= 0.0).then(|| x2.sqrt())
    }

    /// Delta I_half = sqrt(4 epsilon / |alpha|).
    pub fn half_width(&self) -> f64 {
        (4.0 * self.epsilon / self.stiffness).sqrt()
    }

    /// omega_0 = sqrt(|alpha| epsilon), the small-amplitude libration frequency.
    pub fn small_oscillation_frequency(&self) -> f64 {
        (self.stiffness * self.epsilon).sqrt()
    }
}

use crate::math::elliptic::complete_elliptic_k_e;
use std::f64::consts::PI;

/// Below this modulus the libration action uses its series, because E - (1 - k^2) K cancels.
const SMALL_MODULUS: f64 = 1e-2;

/// The coefficients of Yoshida's (1990) fourth-order composition of leapfrogs
/// (Forest & Ruth 1990): w1 = 1/(2 - 2^(1/3)), w0 = -2^(1/3) w1, steps (w1, w0, w1) dt.
const YOSHIDA_W1: f64 = 1.351_207_191_959_657_8;
const YOSHIDA_W0: f64 = -1.702_414_383_919_315_3;

impl Pendulum {
    /// J_sep = 8 sqrt(epsilon/|alpha|) / pi, the libration action of the separatrix (kpc km/s):
    /// the island's phase-space area over 2 pi.
    pub fn separatrix_action(&self) -> f64 {
        8.0 * (self.epsilon / self.stiffness).sqrt() / PI
    }

    /// The elliptic modulus of a libration orbit of energy `h`: k^2 = (h + epsilon)/(2 epsilon),
    /// in [0, 1) for -epsilon <= h < epsilon (a librating orbit reaches theta_max = 2 arcsin k).
    pub fn modulus(&self, h: f64) -> f64 {
        ((h + self.epsilon) / (2.0 * self.epsilon))
            .clamp(0.0, 1.0)
            .sqrt()
    }

    /// J(k) = (1/2 pi) closed integral of x dtheta = (8/pi) sqrt(epsilon/|alpha|) [E(k) - (1 - k^2) K(k)]
    /// (e.g. Lichtenberg & Lieberman 1992, sec. 2.4), as a function of the modulus k.
    /// Series 2 sqrt(eps/|alpha|) k^2 (1 + k^2/8) for small k, where the closed form cancels.
    pub fn action_of_modulus(&self, k: f64) -> f64 {
        let scale = (self.epsilon / self.stiffness).sqrt();
        if k < SMALL_MODULUS {
            return 2.0 * scale * k * k * (1.0 + k * k / 8.0);
        }
        if k >= 1.0 {
            return self.separatrix_action();
        }
        let (big_k, big_e) = complete_elliptic_k_e(k);
        8.0 / PI * scale * (big_e - (1.0 - k) * (1.0 + k) * big_k)
    }

    /// J(H), the libration action of the orbit of energy `h` (kpc km/s), -epsilon <= h < epsilon.
    pub fn libration_action(&self, h: f64) -> f64 {
        self.action_of_modulus(self.modulus(h))
    }

    /// omega(k) = dH/dJ = pi sqrt(|alpha| epsilon) / (2 K(k)), the libration frequency
    /// (per internal time unit) of the orbit of modulus k; omega_0 at k = 0, -> 0 at the separatrix.
    pub fn frequency_of_modulus(&self, k: f64) -> f64 {
        if k >= 1.0 {
            return 0.0;
        }
        let (big_k, _) = complete_elliptic_k_e(k);
        PI * self.small_oscillation_frequency() / (2.0 * big_k)
    }

    /// The modulus of the libration orbit of action `j` (0 <= j < J_sep), by bisection
    /// (J(k) increases monotonically from 0 to J_sep); exact to ~1e-15 in k.
    pub fn modulus_of_action(&self, j: f64) -> f64 {
        let j_sep = self.separatrix_action();
        if j <= 0.0 {
            return 0.0;
        }
        if j >= j_sep {
            return 1.0;
        }
        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if self.action_of_modulus(mid) < j {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// H(J) = epsilon (2 k^2 - 1), the energy of the libration orbit of action `j`.
    pub fn energy_of_action(&self, j: f64) -> f64 {
        let k = self.modulus_of_action(j);
        self.epsilon * (2.0 * k * k - 1.0)
    }

    /// omega(J), the libration frequency of the orbit of action `j`.
    pub fn libration_frequency(&self, j: f64) -> f64 {
        self.frequency_of_modulus(self.modulus_of_action(j))
    }

    /// <x^2> over one libration orbit of action `j`, (kpc km/s)^2. Time average with
    /// dt = dtheta / (|alpha| x): <x^2> = (1/T) closed integral x dtheta / |alpha| = J omega(J) / |alpha|.
    pub fn mean_square_displacement(&self, j: f64) -> f64 {
        j * self.libration_frequency(j) / self.stiffness
    }

    /// D_JJ(J) = D_II <(dJ/dx)^2>_orbit = D_II alpha^2 <x^2> / omega^2 = D_II |alpha| J / omega(J):
    /// the orbit-averaged diffusion coefficient in the libration action of kicks in x = I - I_res
    /// of diffusion coefficient `d_ii` (dJ/dx = (dJ/dH)(dH/dx) = |alpha| x / omega).
    /// Grows like ln(1/(J_sep - J)) at the separatrix, where omega -> 0.
    pub fn action_diffusion(&self, j: f64, d_ii: f64) -> f64 {
        if j <= 0.0 {
            return 0.0;
        }
        let omega = self.libration_frequency(j);
        if omega <= 0.0 {
            return f64::INFINITY;
        }
        d_ii * self.stiffness * j / omega
    }

    /// Advance (theta, x) by `dt` with Hamilton's equations dtheta/dt = |alpha| x,
    /// dx/dt = -epsilon sin(theta): Yoshida's fourth-order symplectic composition of three
    /// drift-kick-drift leapfrogs. The energy error is bounded (no secular drift) and of
    /// order (omega_0 dt)^4; with dt = tau_lib/256 it is ~1e-8 epsilon (tested).
    pub fn advance(&self, theta: &mut f64, x: &mut f64, dt: f64) {
        let (k, e) = (self.stiffness, self.epsilon);
        let (h1, h0) = (YOSHIDA_W1 * dt, YOSHIDA_W0 * dt);
        *theta += 0.5 * h1 * k * *x;
        *x -= h1 * e * theta.sin();
        *theta += 0.5 * (h1 + h0) * k * *x;
        *x -= h0 * e * theta.sin();
        *theta += 0.5 * (h0 + h1) * k * *x;
        *x -= h1 * e * theta.sin();
        *theta += 0.5 * h1 * k * *x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fiducial() -> Pendulum {
        // |alpha| and epsilon of the fiducial co-rotation resonance (kpc^-2, (km/s)^2).
        let l_z: f64 = 230.0 / 35.0 * 229.97;
        Pendulum::new(4.0 * 230.0 * 230.0 / (l_z * l_z), 529.0)
    }

    /// J by direct quadrature of (1/pi) int_{-theta_max}^{theta_max} x(theta) dtheta, with the
    /// substitution sin(theta/2) = k sin(phi) that removes the square-root endpoint singularity.
    fn action_by_quadrature(p: &Pendulum, k: f64) -> f64 {
        // x = sqrt(4 eps/|alpha|) k cos(phi), dtheta = 2 k cos(phi) dphi / sqrt(1 - k^2 sin^2 phi)
        let n = 4000;
        let h = PI / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            let phi = -0.5 * PI + (i as f64 + 0.5) * h;
            let c = phi.cos();
            let s = phi.sin();
            sum += h * (p.half_width() * k * c) * 2.0 * k * c / (1.0 - k * k * s * s).sqrt();
        }
        sum / PI
    }

    #[test]
    fn libration_action_matches_phase_space_area() {
        let p = fiducial();
        for &k in &[0.005, 0.05, 0.3, 0.7, 0.95] {
            let closed = p.action_of_modulus(k);
            let quad = action_by_quadrature(&p, k);
            assert!(
                (closed / quad - 1.0).abs() < 1e-9,
                "k = {k}: {closed} vs {quad}"
            );
        }
        assert!((p.action_of_modulus(1.0 - 1e-12) / p.separatrix_action() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn frequency_is_the_derivative_of_energy_with_action() {
        // omega = dH/dJ, checked by central differences in the modulus.
        let p = fiducial();
        for &k in &[0.1_f64, 0.5, 0.9] {
            let dk = 1e-5;
            let dh = p.epsilon * (2.0 * (k + dk).powi(2) - 2.0 * (k - dk).powi(2));
            let dj = p.action_of_modulus(k + dk) - p.action_of_modulus(k - dk);
            let omega = p.frequency_of_modulus(k);
            // central differences: truncation O((dk/k)^2) = 1e-8 at k = 0.1
            assert!((dh / dj / omega - 1.0).abs() < 1e-7, "k = {k}");
        }
        assert!(
            (p.frequency_of_modulus(0.0) / p.small_oscillation_frequency() - 1.0).abs() < 1e-15
        );
    }

    #[test]
    fn action_inversion_round_trips() {
        let p = fiducial();
        for &h in &[-0.999 * p.epsilon, -0.5 * p.epsilon, 0.0, 0.9 * p.epsilon] {
            let j = p.libration_action(h);
            assert!((p.energy_of_action(j) - h).abs() < 1e-9 * p.epsilon);
        }
    }

    #[test]
    fn mean_square_displacement_matches_time_average_of_orbit() {
        // Integrate one orbit from (theta = 0, x_max) and time-average x^2.
        let p = fiducial();
        let j = 0.6 * p.separatrix_action();
        let h = p.energy_of_action(j);
        let omega = p.libration_frequency(j);
        let period = 2.0 * PI / omega;
        let n = 20_000;
        let dt = period / n as f64;
        let (mut theta, mut x) = (0.0, p.contour_momentum(0.0, h).unwrap());
        let mut sum = 0.0;
        for _ in 0..n {
            sum += x * x;
            p.advance(&mut theta, &mut x, dt);
        }
        let avg = sum / n as f64;
        assert!((avg / p.mean_square_displacement(j) - 1.0).abs() < 1e-6);
        // after one period the orbit closes
        assert!(
            theta.abs() < 1e-6
                && (x * x * p.stiffness / 2.0 - (h + p.epsilon)).abs() < 1e-6 * p.epsilon
        );
    }

    #[test]
    fn yoshida_step_is_fourth_order_and_conserves_energy_over_8_gyr() {
        let p = fiducial();
        let tau = 2.0 * PI / p.small_oscillation_frequency();
        // error after a fixed time for steps tau/64 and tau/128: ratio ~ 2^4
        let run = |steps: usize, periods: f64| {
            let dt = tau / steps as f64;
            let (mut theta, mut x) = (2.0_f64, 0.0_f64);
            let h0 = p.energy(theta, x);
            let mut worst: f64 = 0.0;
            for _ in 0..(steps as f64 * periods) as usize {
                p.advance(&mut theta, &mut x, dt);
                worst = worst.max((p.energy(theta, x) - h0).abs());
            }
            worst / p.epsilon
        };
        let (e64, e128) = (run(64, 3.0), run(128, 3.0));
        let order = (e64 / e128).log2();
        assert!((order - 4.0).abs() < 0.3, "observed order {order}");
        // 8 Gyr = 9.1 tau_lib at the default 256 steps per libration, amplitude theta_max = 2 rad
        let eight_gyr_periods = crate::units::from_gyr(8.0) / tau;
        let worst = run(256, eight_gyr_periods);
        assert!(worst < 1e-6, "energy error {worst} epsilon");
    }

    /// The contour at H = epsilon is the separatrix, and a point of a contour has that energy;
    /// a librating contour (H < epsilon) ends at its turning angle, beyond which it has no x.
    #[test]
    fn contour_momentum_lies_on_its_energy_and_ends_at_the_turning_angle() {
        let p = fiducial();
        for theta in [-3.0, -1.0, 0.0, 0.5, 2.9] {
            let x = p.contour_momentum(theta, p.epsilon).unwrap();
            assert!((x / p.separatrix(theta) - 1.0).abs() < 1e-12, "{theta}");
            let h = -0.3 * p.epsilon;
            if let Some(x) = p.contour_momentum(theta, h) {
                assert!((p.energy(theta, x) - h).abs() < 1e-12 * p.epsilon);
            }
        }
        // H = 0: cos(theta) >= 0, so |theta| <= pi/2
        assert!(p.contour_momentum(1.5, 0.0).is_some());
        assert!(p.contour_momentum(1.7, 0.0).is_none());
    }
}
