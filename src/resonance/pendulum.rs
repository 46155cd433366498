//! The resonance pendulum with the angle measured from the stable point (DESIGN.md 2.2):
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

    /// Delta I_half = sqrt(4 epsilon / |alpha|).
    pub fn half_width(&self) -> f64 {
        (4.0 * self.epsilon / self.stiffness).sqrt()
    }

    /// omega_0 = sqrt(|alpha| epsilon), the small-amplitude libration frequency.
    pub fn small_oscillation_frequency(&self) -> f64 {
        (self.stiffness * self.epsilon).sqrt()
    }
}
