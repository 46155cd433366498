//! `erasure scan`'s text table: one row per point (a view of `report::scan::ScanResult`, in
//! the style of `output::table`: the unit in every column header).

use crate::output::table::{Table, stat_cell};
use crate::report::format::number;
use crate::report::scan::ScanResult;

/// A TOML value as a table cell (strings without their quotes).
fn cell(value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn interval(ci: Option<[f64; 2]>, digits: usize) -> String {
    ci.map_or("-".into(), |[lo, hi]| {
        format!("[{}, {}]", number(lo, digits), number(hi, digits))
    })
}

/// The scan's summary table.
pub fn scan_text(r: &ScanResult) -> String {
    let mut headers = vec!["point".to_string()];
    headers.extend(r.vary.iter().map(|a| a.key.clone()));
    headers.extend(
        [
            "stars",
            "D_II analytic [kpc^2 km^2 s^-2 / Gyr]",
            "t_diff [Gyr]",
            "M_erasure [M_sun]",
            "t_last [Gyr]",
            "escaped at t_last [68% CI]",
            "D_meas at t_last [68% CI] [kpc^2 km^2 s^-2 / Gyr]",
        ]
        .map(String::from),
    );
    let mut t = Table::new(&headers).titled(format!(
        "erasure scan: {} ({} points; D_II and t_diff of each run's kick model, the erasure mass of the paper's fixed-centre model, none if t_diff stays above the bar age)",
        r.scenario_source, r.point_count
    ));
    for p in &r.points {
        let mut row = vec![p.index.to_string()];
        row.extend(p.values.iter().map(|v| cell(&v.value)));
        row.push(p.stars.to_string());
        row.push(number(p.d_ii_analytic_kpc2_km2_s2_per_gyr, 4));
        row.push(p.t_diff_gyr.map_or("inf".into(), |t| number(t, 4)));
        row.push(p.erasure_mass_msun.map_or("none".into(), |m| number(m, 3)));
        row.push(number(p.last_time_gyr, 4));
        row.push(format!(
            "{} {}",
            number(p.escaped_fraction, 4),
            interval(p.escaped_fraction_ci68, 4)
        ));
        row.push(format!(
            "{} {}",
            p.d_ii_measured_kpc2_km2_s2_per_gyr
                .map_or("-".into(), |d| number(d, 4)),
            stat_cell(p.d_ii_measured_ci68_kpc2_km2_s2_per_gyr, |ci| interval(
                Some(ci),
                3
            ))
        ));
        t.push_row(row);
    }
    t.to_string()
}
