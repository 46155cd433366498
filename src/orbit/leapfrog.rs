//! Fixed-step kick-drift-kick leapfrog (Stoermer-Verlet), 2nd order and symplectic for static
//! potentials; with a time-dependent potential the force is evaluated at the drift's midpoint
//! time. Kept to compare against DOP853 (Hairer, Lubich & Wanner 2006, "Geometric Numerical
//! Integration", sec. I.1.4).

use nalgebra::Vector3;

/// `n` leapfrog steps of size h from (t0, x, v); `acceleration(x, t)` in (km/s)^2/kpc.
/// Returns the final position and velocity.
pub fn leapfrog(
    mut acceleration: impl FnMut(&Vector3<f64>, f64) -> Vector3<f64>,
    t0: f64,
    mut x: Vector3<f64>,
    mut v: Vector3<f64>,
    h: f64,
    n: usize,
) -> (Vector3<f64>, Vector3<f64>) {
    // Drift-kick-drift: one force evaluation per step, at the step's midpoint time.
    for i in 0..n {
        let t = t0 + i as f64 * h;
        x += 0.5 * h * v;
        v += h * acceleration(&x, t + 0.5 * h);
        x += 0.5 * h * v;
    }
    (x, v)
}
