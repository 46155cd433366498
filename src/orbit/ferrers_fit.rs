//! Fit a Ferrers (n = 2) bar to the analytic bar (paper `sec:simulations`: "parameters chosen so
//! that the force along the major axis of the bar component alone matches that of the analytic
//! model"; DESIGN.md 2.6).
//!
//! Least squares over radii R_k in [r_min, r_max] on the major axis (z = 0, t = 0):
//! chi^2 = sum_k [F_F(R_k) - F_a(R_k)]^2 / sum_k F_a(R_k)^2, F = -dPhi/dx of the bar alone,
//! minimised by Nelder-Mead over ln M, ln a (and, optionally, the logits of the axis ratios).
//! The analytic quadrupole pushes outward inside R = 2 r_b/3 where a real mass cannot, so the
//! residual never vanishes; the fit and its residuals are outputs, not hidden constants.

use super::ferrers::FerrersBar;
use super::potential::{AnalyticBar3d, Potential};
use nalgebra::Vector3;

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

/// Fit `start`'s parameters (its pattern speed is kept) to `analytic` along the major axis.
pub fn fit_ferrers(
    analytic: &AnalyticBar3d,
    start: &FerrersBar,
    spec: &FerrersFitSpec,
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
        p0.push(logit((a2 / a1).min(0.999)));
        p0.push(logit((a3 / a2).min(0.999)));
    }
    let (best, iterations) = nelder_mead(&chi2, &p0, 0.3, 4000, 1e-14);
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
/// coefficients 1, 2, 1/2, 1/2), from `x0` with initial step `step`, until the spread of f over
/// the simplex falls below `ftol` (absolute) or `max_iter`. Returns (x_best, iterations).
pub fn nelder_mead(
    f: &dyn Fn(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    max_iter: usize,
    ftol: f64,
) -> (Vec<f64>, usize) {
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
        if (values[n] - values[0]).abs() < ftol {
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
                for i in 1..=n {
                    for d in 0..n {
                        simplex[i][d] = simplex[0][d] + 0.5 * (simplex[i][d] - simplex[0][d]);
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
    fn nelder_mead_finds_the_rosenbrock_minimum() {
        let rosen = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let (x, _) = nelder_mead(&rosen, &[-1.2, 1.0], 0.5, 10_000, 1e-20);
        assert!(
            (x[0] - 1.0).abs() < 1e-6 && (x[1] - 1.0).abs() < 1e-6,
            "{x:?}"
        );
    }
}
