//! The statistics of one kick-response cell's samples: the ratio estimators R, slope,
//! response energy and measurement slope with their delta-method errors (the "Per cell" section
//! of `orbit::kick_response`'s module docs, which say what each one measures).

use super::kick_response::Sample;

/// The statistics of one cell's samples (`orbit::kick_response` module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellStatistics {
    pub slope: f64,
    pub slope_error: f64,
    pub scatter: f64,
    pub response: f64,
    pub response_error: f64,
    pub response_energy: f64,
    pub response_energy_error: f64,
    /// sum delta_x0(impulse orbit) Delta I_impulse / sum Delta I_impulse^2: how well the
    /// measurement recovers an exact impulse (the Delta I definition's check).
    pub measurement_slope: f64,
    pub measurement_slope_error: f64,
    /// sum delta_y0^2 / sum delta_x0^2 of the impulse orbit: the slow-angle kick of the
    /// impulse's radial component, which the paper's D_II leaves out.
    pub impulse_angle_share: f64,
    pub rms_impulse: f64,
}

/// The statistics of `samples` (at least two).
pub fn cell_statistics(samples: &[Sample]) -> CellStatistics {
    let n = samples.len() as f64;
    let mean = |f: &dyn Fn(&Sample) -> f64| samples.iter().map(f).sum::<f64>() / n;
    // r = mean(g)/mean(h) and its standard error by the delta method (g - r h has mean 0)
    let ratio = |g: &dyn Fn(&Sample) -> f64, h: &dyn Fn(&Sample) -> f64| {
        let mh = mean(h);
        let r = mean(g) / mh;
        let var = samples
            .iter()
            .map(|s| (g(s) - r * h(s)).powi(2))
            .sum::<f64>()
            / (n - 1.0);
        (r, (var / n).sqrt() / mh.abs())
    };
    let im2 = |s: &Sample| s.delta_i_impulse_measured.powi(2);
    let (slope, slope_error) = ratio(&|s| s.delta_i_sim * s.delta_i_impulse_measured, &im2);
    let scatter = (mean(&|s| (s.delta_i_sim - slope * s.delta_i_impulse_measured).powi(2))
        / mean(&im2))
    .sqrt();
    let (response, response_error) = ratio(&|s| s.delta_i_sim.powi(2), &im2);
    let (response_energy, response_energy_error) =
        ratio(&|s| s.delta_i_sim.powi(2) + s.delta_i_angle.powi(2), &|s| {
            s.delta_i_impulse_measured.powi(2) + s.delta_i_angle_impulse_measured.powi(2)
        });
    let (measurement_slope, measurement_slope_error) =
        ratio(&|s| s.delta_i_impulse_measured * s.delta_i_impulse, &|s| {
            s.delta_i_impulse.powi(2)
        });
    CellStatistics {
        slope,
        slope_error,
        scatter,
        response,
        response_error,
        response_energy,
        response_energy_error,
        measurement_slope,
        measurement_slope_error,
        impulse_angle_share: mean(&|s| s.delta_i_angle_impulse_measured.powi(2)) / mean(&im2),
        rms_impulse: mean(&|s| s.delta_i_impulse.powi(2)).sqrt(),
    }
}
