//! Predictions of the escaped fraction to set beside the Monte Carlo (docs/design.md 2.5).
//!
//! (a) Free diffusion between absorbing walls at +-Delta I_half: the survival series of
//!     `diffusion::free_diffusion_survival`, an analytic function, kept with the other analytic
//!     predictions in `diffusion`; the solver below is checked against it.
//!
//! (b) Slow diffusion inside the pendulum (Delta = (4/pi) tau_lib / t_diff << 1: many librations
//!     per diffusion time). Kicks change x by independent small amounts at rate D_II per unit
//!     time in <Delta x^2>/2; in the action-angle variables (theta_lib, J) of the libration, a
//!     kick Delta x changes J by (dJ/dx) Delta x with dJ/dx = (dJ/dH)(dH/dx) = |alpha| x / omega(J).
//!     Averaging over the libration phase (phase mixing is fast when Delta << 1), the density
//!     P(J, t) in J (phase-space area is dJ dtheta_lib, so a uniform island is uniform in J)
//!     obeys the orbit-averaged Fokker-Planck equation without drift (the kicks preserve phase
//!     volume, so the uniform density is stationary in the absence of boundaries):
//!         dP/dt = d/dJ [ D_JJ(J) dP/dJ ],
//!         D_JJ(J) = D_II <(dJ/dx)^2>_orbit = D_II alpha^2 <x^2>_orbit / omega(J)^2
//!                 = D_II |alpha| J / omega(J)          (using <x^2> = J omega / |alpha|),
//!     with zero flux at J = 0 (D_JJ(0) = 0: the centre is a regular point) and P = 0 at the
//!     separatrix J_sep = 8 sqrt(epsilon/|alpha|)/pi (first passage is escape). The escaped
//!     fraction is 1 - integral_0^J_sep P dJ. Near the stable point J ~ (|alpha| x^2/2)/omega_0,
//!     so D_JJ ~ 2 D_II J |alpha| / (2 omega_0): the linear D_JJ of a 2-D isotropic random walk
//!     in (theta, x) scaled coordinates. (Compare Binney & Tremaine 2008, sec. 7.4.) The limit is
//!     approximate: it fails near the separatrix (omega -> 0, no phase mixing) and when Delta is
//!     not small; the Monte Carlo measures where.
//!
//! The solver ([`reflecting_absorbing_survival`]) is generic: variable-coefficient diffusion on
//! [0, L], reflecting at 0, absorbing at L; conservative finite volumes; Crank-Nicolson in time
//! after four backward-Euler half steps (Rannacher 1984) to damp the start from a delta.
//! [`libration_escaped_fraction`] runs it at two resolutions and reports their difference.

use crate::resonance::Pendulum;

/// The initial density of the J Fokker-Planck problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InitialAction {
    /// All at J = 0 (the stable point).
    Centre,
    /// Uniform on [0, L] (uniform over the island's area).
    Uniform,
    /// All at J = j0.
    At(f64),
}

/// Survival probability integral_0^L P dJ at each of `times` (increasing, > 0) for
/// dP/dt = d/dJ (D(J) dP/dJ) on [0, L], zero flux at 0, P(L) = 0. `cells` finite volumes of width
/// h = L/cells, D evaluated on the faces (at the absorbing face, at L - h/4, the midpoint of the
/// half cell, so a D that diverges integrably at L is allowed); `steps` equal Crank-Nicolson steps
/// over [0, t_last] (each output interval gets its share, at least one).
pub fn reflecting_absorbing_survival(
    diffusion: impl Fn(f64) -> f64,
    length: f64,
    initial: InitialAction,
    times: &[f64],
    cells: usize,
    steps: usize,
) -> Vec<f64> {
    let n = cells.max(2);
    let h = length / n as f64;
    // face conductances c_i = D_face / distance between the nodes it joins (per h for the update)
    let mut face = vec![0.0; n + 1]; // face[i] between cell i-1 and i; face[0] = 0 (reflecting)
    for (i, f) in face.iter_mut().enumerate().take(n).skip(1) {
        *f = diffusion(i as f64 * h) / h;
    }
    face[n] = diffusion(length - 0.25 * h) / (0.5 * h);
    // initial cell densities
    let mut p = vec![0.0; n];
    match initial {
        InitialAction::Centre => p[0] = 1.0 / h,
        InitialAction::Uniform => p.iter_mut().for_each(|v| *v = 1.0 / length),
        InitialAction::At(j0) => {
            let i = ((j0 / h).floor() as usize).min(n - 1);
            p[i] = 1.0 / h;
        }
    }
    // dP_i/dt = (face[i] (P_{i-1} - P_i) + face[i+1] (P_{i+1} - P_i)) / h, P_n = 0
    let apply = |p: &[f64], out: &mut [f64]| {
        for i in 0..n {
            let left = if i > 0 {
                face[i] * (p[i - 1] - p[i])
            } else {
                0.0
            };
            let right_p = if i + 1 < n { p[i + 1] } else { 0.0 };
            out[i] = (left + face[i + 1] * (right_p - p[i])) / h;
        }
    };
    // solve (I - theta dt A) p_new = rhs (tridiagonal, Thomas algorithm)
    let solve = |rhs: &[f64], theta_dt: f64, out: &mut [f64]| {
        let mut a = vec![0.0; n]; // sub
        let mut b = vec![0.0; n]; // diag
        let mut c = vec![0.0; n]; // super
        for i in 0..n {
            let fl = if i > 0 { face[i] } else { 0.0 };
            let fr = face[i + 1];
            b[i] = 1.0 + theta_dt * (fl + fr) / h;
            if i > 0 {
                a[i] = -theta_dt * fl / h;
            }
            if i + 1 < n {
                c[i] = -theta_dt * fr / h;
            }
        }
        let mut cp = vec![0.0; n];
        let mut dp = vec![0.0; n];
        cp[0] = c[0] / b[0];
        dp[0] = rhs[0] / b[0];
        for i in 1..n {
            let m = b[i] - a[i] * cp[i - 1];
            cp[i] = c[i] / m;
            dp[i] = (rhs[i] - a[i] * dp[i - 1]) / m;
        }
        out[n - 1] = dp[n - 1];
        for i in (0..n - 1).rev() {
            out[i] = dp[i] - cp[i] * out[i + 1];
        }
    };
    let t_last = times.last().copied().unwrap_or(0.0);
    let mut t = 0.0;
    let mut started = false;
    let mut ap = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    let mut next = vec![0.0; n];
    let mut out = Vec::with_capacity(times.len());
    for &t_out in times {
        let span = t_out - t;
        let k = ((steps as f64 * span / t_last).round() as usize).max(1);
        let dt = span / k as f64;
        for _ in 0..k {
            if !started {
                // Rannacher start: four backward-Euler steps of dt/4
                for _ in 0..4 {
                    solve(&p, 0.25 * dt, &mut next);
                    std::mem::swap(&mut p, &mut next);
                }
                started = true;
                continue;
            }
            apply(&p, &mut ap);
            for i in 0..n {
                rhs[i] = p[i] + 0.5 * dt * ap[i];
            }
            solve(&rhs, 0.5 * dt, &mut next);
            std::mem::swap(&mut p, &mut next);
        }
        t = t_out;
        out.push((p.iter().sum::<f64>() * h).clamp(0.0, 1.0));
    }
    out
}

/// Finite volumes and Crank-Nicolson steps of the J Fokker-Planck solve behind
/// [`libration_escaped_fraction`]. The scheme is second order in both, so halving both (the
/// solve's reported error bar, `libration_numerical_error` of every run) changes it ~4-fold.
/// With 400 x 4000 that bar is measured at 1e-13 for a short run (0.5 Gyr, 1e8-1e10 M_sun)
/// from the centre and 3.5e-4 from a libration orbit (`initial = "orbit"`, a sharp initial
/// density), below the binomial error of 1e4 stars (~3e-3); the solve costs milliseconds.
pub const FOKKER_PLANCK_CELLS: usize = 400;
pub const FOKKER_PLANCK_STEPS: usize = 4000;

/// The slow-diffusion (J Fokker-Planck) escaped fraction 1 - S(t) at `times` for the pendulum
/// `p` kicked with slow-action diffusion coefficient `d_ii`, and the largest change of that
/// fraction between the resolution used ([`FOKKER_PLANCK_CELLS`] cells, [`FOKKER_PLANCK_STEPS`]
/// steps) and half of it: a numerical error bar for the solve (its convergence check, reported
/// with every run; not an error bar for the slow-diffusion approximation itself).
pub fn libration_escaped_fraction(
    p: &Pendulum,
    d_ii: f64,
    initial: InitialAction,
    times: &[f64],
) -> (Vec<f64>, f64) {
    let j_sep = p.separatrix_action();
    let d = |j: f64| p.action_diffusion(j, d_ii);
    let (cells, steps) = (FOKKER_PLANCK_CELLS, FOKKER_PLANCK_STEPS);
    let fine = reflecting_absorbing_survival(d, j_sep, initial, times, cells, steps);
    let coarse = reflecting_absorbing_survival(d, j_sep, initial, times, cells / 2, steps / 2);
    let err = fine
        .iter()
        .zip(&coarse)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    (fine.iter().map(|s| 1.0 - s).collect(), err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diffusion::free_diffusion_survival;

    #[test]
    fn fokker_planck_solver_matches_free_series_for_constant_diffusion() {
        // reflecting at 0 + absorbing at L is the symmetric half of free diffusion between +-L
        // from x0 = 0 (centre) and of a uniform start (uniform in |x|); second order in h and dt.
        let (d, l) = (1.0, 1.0);
        let times: Vec<f64> = (1..=10).map(|k| 0.1 * k as f64).collect();
        let fp = reflecting_absorbing_survival(|_| d, l, InitialAction::Centre, &times, 400, 4000);
        for (t, s) in times.iter().zip(&fp) {
            let exact = free_diffusion_survival(d, l, 0.0, *t);
            assert!((s - exact).abs() < 2e-4, "t {t}: {s} vs {exact}");
        }
        // uniform start: average the series over x0 in [0, L) (midpoint rule, 2000 points)
        let fp = reflecting_absorbing_survival(|_| d, l, InitialAction::Uniform, &times, 400, 4000);
        for (t, s) in times.iter().zip(&fp) {
            let m = 2000;
            let exact = (0..m)
                .map(|i| free_diffusion_survival(d, l, (i as f64 + 0.5) / m as f64 * l, *t))
                .sum::<f64>()
                / m as f64;
            assert!((s - exact).abs() < 2e-4, "t {t}: {s} vs {exact}");
        }
    }

    #[test]
    fn fokker_planck_error_falls_at_second_order() {
        let times = [0.3];
        let exact = free_diffusion_survival(1.0, 1.0, 0.0, 0.3);
        let err = |n: usize| {
            (reflecting_absorbing_survival(|_| 1.0, 1.0, InitialAction::Centre, &times, n, 10 * n)
                [0]
                - exact)
                .abs()
        };
        let ratio = err(50) / err(100);
        assert!(
            ratio > 3.0 && ratio < 5.5,
            "error ratio {ratio} (4 expected)"
        );
    }

    #[test]
    fn libration_prediction_is_converged_and_monotone() {
        let p = Pendulum::new(0.4, 529.0);
        let d_ii = 0.02 * p.separatrix_action().powi(2);
        let times: Vec<f64> = (1..=8).map(|k| k as f64).collect();
        let (esc, err) = libration_escaped_fraction(&p, d_ii, InitialAction::Centre, &times);
        assert!(err < 2e-3, "resolution error {err}");
        assert!(esc.windows(2).all(|w| w[1] >= w[0]));
        assert!(esc[0] >= 0.0 && esc[7] <= 1.0);
    }
}
