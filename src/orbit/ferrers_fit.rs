//! Fit a Ferrers (n = 2) bar to the analytic bar (paper `sec:simulations`: "parameters chosen so
//! that the force along the major axis of the bar component alone matches that of the analytic
//! model"; docs/design.md 2.6).
//!
//! Least squares over radii R_k in [r_min, r_max] on the major axis (z = 0, t = 0):
//! chi^2 = sum_k [F_F(R_k) - F_a(R_k)]^2 / sum_k F_a(R_k)^2, F = -dPhi/dx of the bar alone,
//! minimised by Nelder-Mead over ln M, ln a (and, optionally, the logits of the axis ratios).
//! The analytic quadrupole pushes outward inside R = 2 r_b/3 where a real mass cannot, so the
//! residual never vanishes; the fit and its residuals are outputs, not hidden constants.
//!
//! Why not argmin's `NelderMead`? Checked on 2026-12-15 against argmin 0.11.0 (its source and
//! `cargo tree` in a scratch crate): it depends on rand 0.9.5, the program on rand 0.10 (a
//! second rand in the build; DEPENDENCIES.md warns against 0.9), and it stops on the standard
//! deviation of f over the simplex alone, with no test of the simplex's size, so it would stop
//! the fit elsewhere and move the fitted M and a by more than rounding; matching
//! [`SimplexSettings`] would need a custom termination anyway. The 60 lines below use the
//! same coefficients (1, 2, 1/2, 1/2) and are tested on Rosenbrock and on a target the fit must
//! recover exactly.

use super::ferrers::FerrersBar;
use super::potential::Potential;
use nalgebra::Vector3;

/// Nelder-Mead settings ([`nelder_mead`]): initial simplex step, iteration cap and the two
/// stopping tolerances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimplexSettings {
    /// Initial step along each parameter (ln M, ln a, logits).
    pub step: f64,
    pub max_iterations: usize,
    /// Stop when max - min of f over the simplex is below this (absolute)...
    pub value_tolerance: f64,
    /// ...and every vertex is within this of the best in every parameter.
    pub size_tolerance: f64,
}

impl SimplexSettings {
    /// The fit's settings. Step 0.3 in ln M and ln a: a 35% change, the size of the error of a
    /// start taken from the paper's quoted bar; chi^2 is a relative squared residual (~1e-2 at
    /// the analytic bar's optimum, 0 for a Ferrers target), so 1e-14 in chi^2 and 1e-9 in the
    /// log-parameters stop at f64's reach for a smooth minimum (chi^2 - chi^2_min ~ dx^2).
    /// The fiducial fits take 65 iterations (axis ratios fixed) and ~1100 (free), so the cap
    /// of 4000 only stops a runaway. Tightening both tolerances 100-fold leaves the fitted M
    /// and a unchanged to the bit (measured: 74 and ~1100 iterations, same best vertex; test
    /// `fit_is_converged_in_its_tolerances`, which asserts less than [`FIT_ACCURACY`]).
    pub const STANDARD: Self = Self {
        step: 0.3,
        max_iterations: 4000,
        value_tolerance: 1e-14,
        size_tolerance: 1e-9,
    };
}

/// The relative accuracy of the fitted mass and semi-major axis that
/// [`SimplexSettings::STANDARD`] gives (see its test).
pub const FIT_ACCURACY: f64 = 1e-6;

/// The start's axis ratios are capped below 1 before their logit is taken (logit(1) = inf).
const AXIS_RATIO_START_CAP: f64 = 0.999;

/// The fit's inputs: radii (kpc) and which parameters are free.
#[derive(Clone, Debug, PartialEq)]
pub struct FerrersFitSpec {
    pub r_min: f64,
    pub r_max: f64,
    pub radii: usize,
    pub fit_axis_ratios: bool,
}

/// The fitted bar, its residuals and the work done.
#[derive(Clone, Debug, PartialEq)]
pub struct FerrersFit {
    pub bar: FerrersBar,
    pub radii: Vec<f64>,
    /// Major-axis force of the analytic bar and of the fitted Ferrers bar, (km/s)^2/kpc.
    pub analytic_force: Vec<f64>,
    pub ferrers_force: Vec<f64>,
    /// sqrt(chi^2): rms residual over rms analytic force.
    pub relative_rms_residual: f64,
    pub iterations: usize,
}

fn major_axis_force(p: &dyn Potential, r: f64) -> f64 {
    p.acceleration(&Vector3::new(r, 0.0, 0.0), 0.0).x
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

/// Decode parameters: [ln M, ln a, logit(b/a), logit((c/a)/(b/a))] (so 0 < c/a <= b/a < 1).
fn decode(p: &[f64], start: &FerrersBar, fit_axis_ratios: bool) -> (f64, f64, f64, f64) {
    let [a1, a2, a3] = start.semi_axes;
    let (qy, qz) = if fit_axis_ratios {
        let qy = sigmoid(p[2]);
        (qy, qy * sigmoid(p[3]))
    } else {
        (a2 / a1, a3 / a1)
    };
    (p[0].exp(), p[1].exp(), qy, qz)
}

/// Fit `start`'s parameters (its pattern speed is kept) so that its major-axis force matches
/// that of the bar-only potential `analytic` (the analytic bar, usually) at t = 0.
pub fn fit_ferrers(
    analytic: &dyn Potential,
    start: &FerrersBar,
    spec: &FerrersFitSpec,
) -> FerrersFit {
    fit_ferrers_with(analytic, start, spec, &SimplexSettings::STANDARD)
}

/// [`fit_ferrers`] with other simplex settings (convergence checks).
pub fn fit_ferrers_with(
    analytic: &dyn Potential,
    start: &FerrersBar,
    spec: &FerrersFitSpec,
    settings: &SimplexSettings,
) -> FerrersFit {
    let radii: Vec<f64> = (0..spec.radii)
        .map(|k| spec.r_min + (spec.r_max - spec.r_min) * k as f64 / (spec.radii.max(2) - 1) as f64)
        .collect();
    let target: Vec<f64> = radii
        .iter()
        .map(|&r| major_axis_force(analytic, r))
        .collect();
    let norm: f64 = target.iter().map(|f| f * f).sum();
    let omega = start.pattern_speed;
    let build = |p: &[f64]| {
        let (m, a, qy, qz) = decode(p, start, spec.fit_axis_ratios);
        FerrersBar::new(m, a, qy, qz, omega).ok()
    };
    let chi2 = |p: &[f64]| match build(p) {
        Some(bar) => {
            radii
                .iter()
                .zip(&target)
                .map(|(&r, f)| (major_axis_force(&bar, r) - f).powi(2))
                .sum::<f64>()
                / norm
        }
        None => f64::INFINITY,
    };
    let [a1, a2, a3] = start.semi_axes;
    let mut p0 = vec![start.mass.ln(), a1.ln()];
    if spec.fit_axis_ratios {
        p0.push(logit((a2 / a1).min(AXIS_RATIO_START_CAP)));
        p0.push(logit((a3 / a2).min(AXIS_RATIO_START_CAP)));
    }
    let (best, iterations) = nelder_mead(&chi2, &p0, settings);
    let bar = build(&best).expect("the simplex never keeps an invalid bar");
    let ferrers_force: Vec<f64> = radii.iter().map(|&r| major_axis_force(&bar, r)).collect();
    FerrersFit {
        relative_rms_residual: chi2(&best).sqrt(),
        bar,
        radii,
        analytic_force: target,
        ferrers_force,
        iterations,
    }
}

/// Nelder-Mead simplex minimisation (Nelder & Mead 1965, Comput. J. 7, 308; standard
/// coefficients 1, 2, 1/2, 1/2), from `x0` with initial step `settings.step`, until the spread
/// of f over the simplex falls below `settings.value_tolerance` (absolute) and its size below
/// `settings.size_tolerance`, or `settings.max_iterations`. Returns (x_best, iterations).
pub fn nelder_mead(
    f: &dyn Fn(&[f64]) -> f64,
    x0: &[f64],
    settings: &SimplexSettings,
) -> (Vec<f64>, usize) {
    let (step, max_iter, ftol) = (
        settings.step,
        settings.max_iterations,
        settings.value_tolerance,
    );
    let n = x0.len();
    let mut simplex: Vec<Vec<f64>> = vec![x0.to_vec()];
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += step;
        simplex.push(x);
    }
    let mut values: Vec<f64> = simplex.iter().map(|x| f(x)).collect();
    let mut iter = 0;
    while iter < max_iter {
        iter += 1;
        let mut idx: Vec<usize> = (0..=n).collect();
        idx.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        simplex = idx.iter().map(|&i| simplex[i].clone()).collect();
        values = idx.iter().map(|&i| values[i]).collect();
        let size = (1..=n)
            .flat_map(|i| (0..n).map(move |d| (i, d)))
            .map(|(i, d)| (simplex[i][d] - simplex[0][d]).abs())
            .fold(0.0, f64::max);
        if (values[n] - values[0]).abs() < ftol && size < settings.size_tolerance {
            break;
        }
        let centroid: Vec<f64> = (0..n)
            .map(|d| simplex[..n].iter().map(|x| x[d]).sum::<f64>() / n as f64)
            .collect();
        let along = |t: f64| -> Vec<f64> {
            (0..n)
                .map(|d| centroid[d] + t * (simplex[n][d] - centroid[d]))
                .collect()
        };
        let xr = along(-1.0);
        let fr = f(&xr);
        if fr < values[0] {
            let xe = along(-2.0);
            let fe = f(&xe);
            if fe < fr {
                simplex[n] = xe;
                values[n] = fe;
            } else {
                simplex[n] = xr;
                values[n] = fr;
            }
        } else if fr < values[n - 1] {
            simplex[n] = xr;
            values[n] = fr;
        } else {
            let xc = if fr < values[n] {
                along(-0.5)
            } else {
                along(0.5)
            };
            let fc = f(&xc);
            if fc < values[n].min(fr) {
                simplex[n] = xc;
                values[n] = fc;
            } else {
                let best = simplex[0].clone();
                for i in 1..=n {
                    for (x, b) in simplex[i].iter_mut().zip(&best) {
                        *x = b + 0.5 * (*x - b);
                    }
                    values[i] = f(&simplex[i]);
                }
            }
        }
    }
    let best = (0..=n)
        .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap_or(0);
    (simplex[best].clone(), iter)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_the_parameters_of_a_ferrers_target() {
        // A target that a Ferrers bar can match exactly: the fit must find it (chi^2 -> 0) from
        // a start 40% off in mass and 20% off in length.
        let truth = FerrersBar::new(2e9, 4.0, 0.5, 0.3, 35.0).unwrap();
        let start = FerrersBar::new(1.2e9, 3.2, 0.5, 0.3, 35.0).unwrap();
        let spec = FerrersFitSpec {
            r_min: 0.5,
            r_max: 10.0,
            radii: 40,
            fit_axis_ratios: false,
        };
        let fit = fit_ferrers(&truth, &start, &spec);
        assert!((fit.bar.mass / 2e9 - 1.0).abs() < 1e-5, "{}", fit.bar.mass);
        assert!((fit.bar.semi_axes[0] / 4.0 - 1.0).abs() < 1e-5);
        assert!(fit.relative_rms_residual < 1e-5);
    }

    #[test]
    fn fit_is_converged_in_its_tolerances() {
        // The command's fit: the analytic bar (fiducial halo, co-rotation normalisation) by a
        // Ferrers bar from the scenario's start, over r_b .. 1.5 r_CR, 96 radii, with and
        // without free axis ratios; 100-fold tighter tolerances move M and a by < FIT_ACCURACY.
        use crate::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
        use crate::orbit::AnalyticBar3d;
        let halo = CoredLogHalo::new(230.0, 0.1);
        let bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo);
        let analytic = AnalyticBar3d::new(bar, None);
        let start = FerrersBar::new(10f64.powf(9.15), 3.5, 0.4, 1.0 / 3.5, 35.0).unwrap();
        let tight = SimplexSettings {
            value_tolerance: 1e-2 * SimplexSettings::STANDARD.value_tolerance,
            size_tolerance: 1e-2 * SimplexSettings::STANDARD.size_tolerance,
            ..SimplexSettings::STANDARD
        };
        for fit_axis_ratios in [false, true] {
            let spec = FerrersFitSpec {
                r_min: 1.6,
                r_max: 1.5 * 230.0 / 35.0,
                radii: 96,
                fit_axis_ratios,
            };
            let a = fit_ferrers(&analytic, &start, &spec);
            let b = fit_ferrers_with(&analytic, &start, &spec, &tight);
            let dm = (a.bar.mass / b.bar.mass - 1.0).abs();
            let da = (a.bar.semi_axes[0] / b.bar.semi_axes[0] - 1.0).abs();
            eprintln!(
                "axis ratios free {fit_axis_ratios}: {} vs {} iterations, dM {dm:e}, da {da:e}, \
                 residual {} vs {}",
                a.iterations, b.iterations, a.relative_rms_residual, b.relative_rms_residual
            );
            assert!(a.iterations < SimplexSettings::STANDARD.max_iterations);
            assert!(
                dm < FIT_ACCURACY && da < FIT_ACCURACY,
                "dM {dm:e}, da {da:e}"
            );
            assert!(b.relative_rms_residual <= a.relative_rms_residual + 1e-12);
        }
    }

    #[test]
    fn nelder_mead_finds_the_rosenbrock_minimum() {
        let rosen = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let settings = SimplexSettings {
            step: 0.5,
            max_iterations: 10_000,
            value_tolerance: 1e-20,
            size_tolerance: 1e-9,
        };
        let (x, _) = nelder_mead(&rosen, &[-1.2, 1.0], &settings);
        assert!(
            (x[0] - 1.0).abs() < 1e-6 && (x[1] - 1.0).abs() < 1e-6,
            "{x:?}"
        );
    }
}
