//! The content of `validation/REPORT.md`: the paper's numbers and claims beside ours
//! ([`validation_rows`]), Table 2 ([`table2_markdown`]), the Monte Carlo's verdicts on the
//! diffusion approximation ([`mc_verdicts`]) and the rare-event table
//! ([`rare_event_markdown`]), each computed from the reports it is given.

use super::analytic::{AnalyticReport, analytic};
use super::figures::monte_carlo::McRun;
use super::figures::{FigureDataError, nearest, with_overrides};
use super::flyby::FlybyGridReport;
use super::paper;
use super::variants::*;
use crate::montecarlo::statistics::{Stat, stat_cell};
use crate::scenario::Scenario;
use crate::units;
use serde::Serialize;

/// One row of `validation/REPORT.md`: a number or claim of the paper beside ours, computed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ValidationRow {
    pub quantity: String,
    /// Where the paper says it (LaTeX label or section).
    pub source: String,
    pub paper: String,
    pub ours: String,
    /// ours / paper where both are numbers.
    pub ratio: Option<f64>,
    pub verdict: String,
}

fn cumulative_at(r: &AnalyticReport, mass: f64) -> Option<&super::analytic::CumulativePoint> {
    r.cumulative
        .iter()
        .min_by(|a, b| {
            let da = (a.mass_max_msun.ln() - mass.ln()).abs();
            let db = (b.mass_max_msun.ln() - mass.ln()).abs();
            da.total_cmp(&db)
        })
        .filter(|p| (p.mass_max_msun.ln() - mass.ln()).abs() < 0.05)
}

fn mass_text(m: Option<f64>) -> String {
    m.map_or("none (t_diff(<M) > bar age for every M)".into(), |m| {
        format!("{m:.2e} M_sun")
    })
}

/// The rows of `validation/REPORT.md` computed from analytic reports of `base` and its variants
/// (Table 1, the erasure-mass headline, the density scalings, the 1e7 M_sun insensitivity, WDM,
/// Hernquist, B_P and B_H, what the calibrated kicks change), if given the flyby grid of
/// `report::flyby_grid` (Table 2's R^2 at the paper's reference delay, 0.025 Gyr) and the Monte
/// Carlo runs of `mc_runs` (the diffusion approximation's verdict at the last output time). The
/// paper's values come from `report::paper`.
pub fn validation_rows(
    base: &Scenario,
    mc: Option<&[McRun]>,
    grid: Option<&FlybyGridReport>,
) -> Result<Vec<ValidationRow>, FigureDataError> {
    let ours = analytic(base)?;
    let printed = report_with(base, &printed_bar_overrides())?;
    let mut rows = table1_rows(base)?;
    rows.extend(erasure_rows(base, &ours, &printed)?);
    rows.extend(dark_matter_rows(base, &ours)?);
    rows.extend(impact_integral_rows(base)?);
    rows.extend(calibrated_rows(base)?);
    rows.extend(grid.map_or_else(Vec::new, table2_rows));
    rows.extend(mc_rows(mc.unwrap_or(&[])));
    Ok(rows)
}

/// The analytic report of `base` with `sets` applied.
fn report_with(
    base: &Scenario,
    sets: &[(&str, toml::Value)],
) -> Result<AnalyticReport, FigureDataError> {
    Ok(analytic(&with_overrides(base, sets)?)?)
}

/// Table 1: printed to two decimals, so "reproduced" within half the last digit.
fn table1_rows(base: &Scenario) -> Result<Vec<ValidationRow>, FigureDataError> {
    let with = |sets: &[(&str, toml::Value)]| report_with(base, sets);
    let mut rows = Vec::new();
    for (omega, printed) in paper::TABLE1_HALF_WIDTH_RATIOS {
        let r = with(&pattern_speed_overrides(omega))?;
        for (k, (name, _)) in paper::TABLE1_RESONANCES.iter().enumerate() {
            let Some(ours) = r.half_width_ratios.iter().find(|h| h.resonance == *name) else {
                continue;
            };
            let ok = (ours.ratio - printed[k]).abs() <= 0.005 + 1e-9;
            rows.push(ValidationRow {
                quantity: format!(
                    "Delta I_half({name}) / Delta I_half(CR), Omega_p = {omega} km/s/kpc"
                ),
                source: "tab:resonances".into(),
                paper: format!("{:.2}", printed[k]),
                ours: format!("{:.3}", ours.ratio),
                ratio: Some(ours.ratio / printed[k]),
                verdict: if ok {
                    "reproduced (to the printed digits)".into()
                } else {
                    "differs beyond the printed digits".into()
                },
            });
        }
    }
    Ok(rows)
}

/// The erasure mass and its scalings, for our bar (`ours`: the analytic report of `base`) and
/// the bar as printed (`printed`).
fn erasure_rows(
    base: &Scenario,
    ours: &AnalyticReport,
    printed: &AnalyticReport,
) -> Result<Vec<ValidationRow>, FigureDataError> {
    let with = |sets: &[(&str, toml::Value)]| report_with(base, sets);
    let mut rows = Vec::new();
    // The headline: erased by the population above ~1e8 M_sun (sec:conclusions, fig:timescale).
    for (label, r, why) in [
        (
            "bar normalised at co-rotation (ours, docs/design.md)",
            ours,
            "differs: with the bar normalised at co-rotation (docs/design.md, bar normalisation) Delta I_half is wide and t_diff long",
        ),
        ("bar as printed (paper's formula)", printed, ""),
    ] {
        let m = r.erasure_mass_msun;
        let reproduced = m.is_some_and(|m| (3e7..=3e8).contains(&m));
        rows.push(ValidationRow {
            quantity: format!("erasure mass: t_diff(<M) = {} Gyr, {label}", r.bar_age_gyr),
            source: "sec:conclusions, fig:timescale".into(),
            paper: "~1e8 M_sun".into(),
            ours: mass_text(m),
            ratio: m.map(|m| m / 1e8),
            verdict: if reproduced {
                "reproduced (within a factor 3 of 1e8 M_sun)".into()
            } else if why.is_empty() {
                "differs: not within a factor 3 of 1e8 M_sun".into()
            } else {
                why.into()
            },
        });
    }
    // Below 1e7 M_sun the resonance is insensitive: t_diff(<1e7) > bar age.
    for (label, r) in [("ours", ours), ("bar as printed", printed)] {
        if let Some(p) = cumulative_at(r, 1e7) {
            let t = p.t_diff_gyr.unwrap_or(f64::INFINITY);
            rows.push(ValidationRow {
                quantity: format!("t_diff(<1e7 M_sun) against the bar age, {label}"),
                source: "abstract, sec:conclusions".into(),
                paper: format!("> {} Gyr (insensitive below 1e7 M_sun)", r.bar_age_gyr),
                ours: format!("{t:.3e} Gyr"),
                ratio: None,
                verdict: if t > r.bar_age_gyr {
                    "reproduced".into()
                } else {
                    "differs: t_diff(<1e7 M_sun) is below the bar age".into()
                },
            });
        }
    }
    // Density scalings 1/3 and 1/6 (fig:constraints): t_diff stays above the bar age up to 1e8
    // and 1e9 M_sun respectively, i.e. the erasure mass is at least that.
    for (scale, limit, name) in DENSITY_SCALINGS {
        for (label, printed) in [("ours", false), ("bar as printed", true)] {
            let r = with(&with_printed_bar(density_overrides(scale), printed))?;
            let m = r.erasure_mass_msun;
            rows.push(ValidationRow {
                quantity: format!("erasure mass with the density x {name}, {label}"),
                source: "fig:constraints".into(),
                paper: format!(">= ~{limit:.0e} M_sun"),
                ours: mass_text(m),
                ratio: m.map(|m| m / limit),
                verdict: if m.is_none_or(|m| m >= limit / 2.0) {
                    "reproduced (erasure mass above ~half the stated limit, or none)".into()
                } else {
                    "differs: erased below the stated mass".into()
                },
            });
        }
    }
    Ok(rows)
}

/// WDM and the Hernquist profile against CDM with Plummer subhaloes (`ours`: the analytic
/// report of `base`).
fn dark_matter_rows(
    base: &Scenario,
    ours: &AnalyticReport,
) -> Result<Vec<ValidationRow>, FigureDataError> {
    let with = |sets: &[(&str, toml::Value)]| report_with(base, sets);
    let mut rows = Vec::new();
    // WDM reduces D_II below ~1e8 M_sun (sec:conclusions).
    for kev in VALIDATION_WDM_KEV {
        let r = with(&wdm_overrides(kev))?;
        if let (Some(w), Some(c)) = (cumulative_at(&r, 1e8), cumulative_at(ours, 1e8)) {
            let q = w.d_ii_kpc2_km2_s2_per_gyr / c.d_ii_kpc2_km2_s2_per_gyr;
            rows.push(ValidationRow {
                quantity: format!("D_II(<1e8 M_sun), WDM {kev} keV / CDM"),
                source: "sec:conclusions, fig:diffusion_coefficient".into(),
                paper: "< 1 (reduced)".into(),
                ours: format!("{q:.3}"),
                ratio: None,
                verdict: if q < 1.0 {
                    "reproduced".into()
                } else {
                    "differs: not reduced".into()
                },
            });
        }
    }
    // Hernquist against Plummer: "minimal difference" (app. A, fig:subhalo_type_compare).
    let h = with(&hernquist_overrides())?;
    if let (Some(a), Some(b)) = (h.cumulative.last(), ours.cumulative.last()) {
        let q = a.d_ii_kpc2_km2_s2_per_gyr / b.d_ii_kpc2_km2_s2_per_gyr;
        rows.push(ValidationRow {
            quantity: "D_II(<M_max), exact Hernquist (r_s = 1.05 kpc) / Plummer (1.62 kpc)".into(),
            source: "fig:subhalo_type_compare".into(),
            paper: "~1 (minimal difference)".into(),
            ours: format!("{q:.3}"),
            ratio: Some(q),
            verdict: if (q - 1.0).abs() < 0.25 {
                "reproduced (within 25%)".into()
            } else {
                "differs by more than 25%".into()
            },
        });
    }
    Ok(rows)
}

/// B_P and B_H: the b_max >> r_s limit of B(M) + ln M at 1e8 M_sun, with the scenario's b_max
/// and r_s(M) (Plummer, r_8 = 1.62 kpc) and with r_8 = 1.05 kpc (the paper's Appendix A),
/// printed to two decimals; and the full integrals at finite b_max beside them. No analytic
/// report is needed: these rows are quick to compute alone.
pub fn impact_integral_rows(base: &Scenario) -> Result<Vec<ValidationRow>, FigureDataError> {
    let mut rows = Vec::new();
    let b_max = base.population().max_impact_parameter;
    let b_of = |s: &Scenario, exact: bool| {
        let p = s.population().profile;
        1e8f64.ln()
            + if exact {
                p.impact_integral(1e8, b_max)
            } else {
                p.impact_integral_large_b_max_limit(1e8, b_max)
            }
    };
    let r105 = with_overrides(base, &appendix_a_overrides())?;
    let hernquist = with_overrides(base, &hernquist_overrides())?;
    for (quantity, s, exact, printed) in [
        (
            "B_P = ln(b_max^2/kappa) - 1, Plummer r_s(M)",
            base,
            false,
            paper::B_PLUMMER,
        ),
        (
            "B_H: the same with r_s = 1.05 kpc (M/1e8)^1/2 (Appendix A)",
            &r105,
            false,
            paper::B_HERNQUIST,
        ),
        (
            "B(1e8 M_sun) + ln 1e8, full Plummer integral at finite b_max",
            base,
            true,
            paper::B_PLUMMER,
        ),
        (
            "B(1e8 M_sun) + ln 1e8, exact Hernquist impulse, r_s = 1.05 kpc (M/1e8)^1/2",
            &hernquist,
            true,
            paper::B_HERNQUIST,
        ),
    ] {
        let ours = b_of(s, exact);
        let ok = (ours - printed).abs() <= 0.005 + 1e-9;
        rows.push(ValidationRow {
            quantity: quantity.into(),
            source: "sec:many_subhaloes, Appendix A".into(),
            paper: format!("{printed:.2}"),
            ours: format!("{ours:.3}"),
            ratio: Some(ours / printed),
            verdict: if ok {
                "reproduced (to the printed digits)".into()
            } else if exact && s.population().profile.kind == crate::subhalo::ProfileKind::Hernquist {
                format!(
                    "differs: the paper's B_H keeps the Plummer kick and only changes r_s; the exact Hernquist impulse gives {:.1}% {}",
                    100.0 * (ours / printed - 1.0).abs(),
                    if ours < printed { "less" } else { "more" }
                )
            } else {
                format!(
                    "differs by {:.3} (finite b_max: ln(1 + r_s^2/b_max^2) + r_s^2/(b_max^2 + r_s^2) - 1 instead of the limit)",
                    ours - printed
                )
            },
        });
    }
    Ok(rows)
}

/// What the calibrated kicks change: D_II(<M_max), t_diff and the erasure mass with each
/// encounter's mean-square kick scaled by the response measured from orbits (the shipped
/// table of the variant's host), against the impulse (the paper). A variant whose host has no
/// shipped table (loading refuses it, `scenario::response_table`) gets one row saying so.
fn calibrated_rows(base: &Scenario) -> Result<Vec<ValidationRow>, FigureDataError> {
    let with = |sets: &[(&str, toml::Value)]| report_with(base, sets);
    let mut rows = Vec::new();
    for (label, printed) in [("ours", false), ("bar as printed", true)] {
        let imp = with(&with_printed_bar(Vec::new(), printed))?;
        let cal = match with_overrides(base, &with_printed_bar(calibrated_overrides(), printed)) {
            Ok(s) => analytic(&s)?,
            Err(crate::scenario::ScenarioError::Invalid { error, .. })
                if error.key == "subhaloes.response" =>
            {
                rows.push(ValidationRow {
                    quantity: format!("calibrated kicks, {label}"),
                    source: "docs/design.md 2.7".into(),
                    paper: "impulse (R = 1)".into(),
                    ours: "not computed".into(),
                    ratio: None,
                    verdict: format!(
                        "no shipped kick-response table for this host: {}",
                        error.allowed
                    ),
                });
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        let (Some(a), Some(b)) = (imp.cumulative.last(), cal.cumulative.last()) else {
            continue;
        };
        let q = b.d_ii_kpc2_km2_s2_per_gyr / a.d_ii_kpc2_km2_s2_per_gyr;
        let t = |p: &super::analytic::CumulativePoint| {
            p.t_diff_gyr
                .map_or("infinite".into(), |t| format!("{t:.3} Gyr"))
        };
        rows.push(ValidationRow {
            quantity: format!(
                "calibrated kicks: D_II(<{:.0e} M_sun) calibrated / impulse, {label}",
                a.mass_max_msun
            ),
            source: "sec:comparison_results (impulse approximation), docs/design.md 2.7".into(),
            paper: format!(
                "impulse (R = 1): D_II = {:.1} kpc^2 (km/s)^2/Gyr",
                a.d_ii_kpc2_km2_s2_per_gyr
            ),
            ours: format!(
                "{q:.3} (D_II = {:.1} kpc^2 (km/s)^2/Gyr; t_diff {} -> {})",
                b.d_ii_kpc2_km2_s2_per_gyr,
                t(a),
                t(b)
            ),
            ratio: Some(q),
            verdict: format!(
                "the impulse {} D_II by a factor {:.2}: t_diff x {:.2}",
                if q < 1.0 {
                    "overestimates"
                } else {
                    "underestimates"
                },
                if q < 1.0 { 1.0 / q } else { q },
                1.0 / q
            ),
        });
        rows.push(ValidationRow {
            quantity: format!(
                "calibrated kicks: erasure mass (t_diff(<M) = {} Gyr), {label}",
                cal.bar_age_gyr
            ),
            source: "sec:conclusions with the calibrated response".into(),
            paper: "~1e8 M_sun (impulse)".into(),
            ours: format!(
                "{} (impulse: {})",
                mass_text(cal.erasure_mass_msun),
                mass_text(imp.erasure_mass_msun)
            ),
            ratio: cal.erasure_mass_msun.map(|m| m / 1e8),
            verdict: match (cal.erasure_mass_msun, imp.erasure_mass_msun) {
                (Some(c), Some(i)) => format!(
                    "calibrated kicks move the erasure mass by a factor {:.2}",
                    c / i
                ),
                (None, None) => "no erasure mass with either kick".into(),
                (None, Some(_)) => "calibrated kicks remove the erasure".into(),
                (Some(_), None) => "calibrated kicks create an erasure mass".into(),
            },
        });
    }
    Ok(rows)
}

/// Table 2: R^2 at the paper's reference delay, per mass decade and over all masses, from a
/// flyby grid of `report::flyby_grid` in the table's layout (none otherwise); R^2 is sensitive
/// to the few largest kicks, so "reproduced" is |ours - paper| <= 0.1.
pub fn table2_rows(grid: &FlybyGridReport) -> Vec<ValidationRow> {
    let (g, mut rows) = (grid, Vec::new());
    if paper::is_table2_layout(&g.masses_msun, &g.delays_gyr) {
        let d = nearest(&g.delays_gyr, 0.025);
        for row in 0..paper::TABLE2_R2.len() {
            let (ours, name) = if row < g.r2_per_mass.len() {
                (
                    g.r2_per_mass[row][d],
                    format!("M = {:.0e} M_sun", paper::TABLE2_MASSES_MSUN[row]),
                )
            } else {
                (g.r2_all_masses[d], "all masses".to_string())
            };
            let printed = paper::TABLE2_R2[row][d];
            rows.push(ValidationRow {
                quantity: format!(
                    "R^2(Delta L_z^sim, impulse) at dt = {} Gyr, {name} ({} grid: {} b x {} |w| x {} slow angles)",
                    g.delays_gyr[d], g.geometry, g.impact_parameters, g.subhalo_speeds, g.slow_angles
                ),
                source: "tab:r2_scores".into(),
                paper: format!("{printed:.2}"),
                ours: format!("{ours:.3}"),
                ratio: Some(ours / printed),
                verdict: if (ours - printed).abs() <= 0.1 {
                    "reproduced (within 0.1)".into()
                } else if ours.signum() == printed.signum() {
                    format!("differs by {:.2} (same sign)", ours - printed)
                } else {
                    format!("differs by {:.2} (sign differs)", ours - printed)
                },
            });
        }
    }
    rows
}

/// The Monte Carlo's verdict on the diffusion approximation at the last output time of each
/// run of `report::figures::monte_carlo::mc_runs`.
pub fn mc_rows(runs: &[McRun]) -> Vec<ValidationRow> {
    let mut rows = Vec::new();
    for run in runs {
        let s = &run.summary;
        let (Some(last), Some(t)) = (
            s.series.last(),
            s.series.last().map(|p| units::to_gyr(p.time)),
        ) else {
            continue;
        };
        let ci = last.escaped_ci68;
        let k = s.series.len() - 1;
        let mut preds = Vec::new();
        if let Some(j) = &s.predicted_escaped_libration {
            preds.push(("J-FP", j[k]));
        }
        if s.predicted_escaped_free
            .get(k)
            .is_some_and(|v| v.is_finite())
        {
            preds.push(("free series", s.predicted_escaped_free[k]));
        }
        for (name, p) in preds {
            rows.push(ValidationRow {
                quantity: format!(
                    "escaped fraction at {t:.1} Gyr, {}: {name} prediction",
                    run.label
                ),
                source: "Monte Carlo (sec:diffusion's approximation)".into(),
                paper: format!("{p:.4} (prediction)"),
                ours: format!(
                    "{:.4} [{:.4}, {:.4}] (68% CI, {} stars)",
                    last.escaped.value, ci.lo, ci.hi, s.stars
                ),
                ratio: (p > 0.0).then(|| last.escaped.value / p),
                verdict: if ci.contains(p) {
                    "agrees within the 68% interval".into()
                } else {
                    format!(
                        "differs: prediction outside the 68% interval ({})",
                        if p > ci.hi {
                            "overpredicts"
                        } else {
                            "underpredicts"
                        }
                    )
                },
            });
        }
    }
    rows
}

/// The rows as a Markdown table.
pub fn validation_markdown(rows: &[ValidationRow]) -> String {
    let mut out = String::from(
        "| quantity | source | paper | ours | ratio ours/paper | verdict |\n|---|---|---|---|---|---|\n",
    );
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            r.quantity,
            r.source,
            r.paper,
            r.ours,
            r.ratio.map_or("".into(), |q| format!("{q:.3}")),
            r.verdict
        ));
    }
    out
}

/// Table `tab:r2_scores`, ours beside the paper's, as Markdown (rows: mass decades and all
/// masses; columns: delays), or None if the grid does not have the table's layout.
pub fn table2_markdown(g: &FlybyGridReport) -> Option<String> {
    if !paper::is_table2_layout(&g.masses_msun, &g.delays_gyr) {
        return None;
    }
    let mut out = String::from("| M [M_sun] |");
    for d in &g.delays_gyr {
        out.push_str(&format!(" dt = {d} Gyr: paper / ours |"));
    }
    out.push_str("\n|---|");
    out.push_str(&"---|".repeat(g.delays_gyr.len()));
    out.push('\n');
    for (row, printed) in paper::TABLE2_R2.iter().enumerate() {
        let ours = if row < g.r2_per_mass.len() {
            &g.r2_per_mass[row]
        } else {
            &g.r2_all_masses
        };
        let name = paper::TABLE2_MASSES_MSUN
            .get(row)
            .map_or("all".to_string(), |m| format!("{m:.0e}"));
        out.push_str(&format!("| {name} |"));
        for (p, o) in printed.iter().zip(ours) {
            out.push_str(&format!(" {p:.2} / {o:.2} |"));
        }
        out.push('\n');
    }
    Some(out)
}

/// The Monte Carlo's verdict on the diffusion approximation at one output time of one run: the
/// measured escaped fraction with its Clopper-Pearson 68% interval against the J Fokker-Planck
/// and free-series predictions.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct McVerdict {
    pub run: String,
    pub time_gyr: f64,
    pub stars: u64,
    pub escaped: f64,
    pub ci68: (f64, f64),
    pub j_fp: Option<f64>,
    pub free_series: Option<f64>,
}

impl McVerdict {
    fn verdict(&self, p: Option<f64>) -> &'static str {
        match p {
            None => "no prediction",
            Some(p) if p >= self.ci68.0 && p <= self.ci68.1 => "agrees",
            Some(p) if p > self.ci68.1 => "overpredicts",
            Some(_) => "underpredicts",
        }
    }
    pub fn j_fp_verdict(&self) -> &'static str {
        self.verdict(self.j_fp)
    }
    pub fn free_series_verdict(&self) -> &'static str {
        self.verdict(self.free_series)
    }
}

/// The verdicts of each run at the output times nearest `times_gyr` (each time once).
pub fn mc_verdicts(runs: &[McRun], times_gyr: &[f64]) -> Vec<McVerdict> {
    let mut out = Vec::new();
    for run in runs {
        let s = &run.summary;
        let t: Vec<f64> = s.series.iter().map(|p| units::to_gyr(p.time)).collect();
        let mut done = Vec::new();
        for &want in times_gyr {
            let k = nearest(&t, want);
            if t.is_empty() || done.contains(&k) || (t[k] - want).abs() > 0.5 * want {
                continue;
            }
            done.push(k);
            let p = &s.series[k];
            let ci = p.escaped_ci68;
            out.push(McVerdict {
                run: run.label.clone(),
                time_gyr: t[k],
                stars: s.stars,
                escaped: p.escaped.value,
                ci68: (ci.lo, ci.hi),
                j_fp: s.predicted_escaped_libration.as_ref().map(|j| j[k]),
                free_series: s
                    .predicted_escaped_free
                    .get(k)
                    .copied()
                    .filter(|v| v.is_finite()),
            });
        }
    }
    out
}

/// The verdicts as a Markdown table.
pub fn mc_verdict_markdown(v: &[McVerdict]) -> String {
    let mut out = String::from(
        "| run | t [Gyr] | escaped (68% CI) | J-FP | verdict | free series | verdict |\n|---|---|---|---|---|---|---|\n",
    );
    let f = |p: Option<f64>| p.map_or("".into(), |p| format!("{p:.4}"));
    for r in v {
        out.push_str(&format!(
            "| {} | {:.2} | {:.4} [{:.4}, {:.4}] | {} | {} | {} | {} |\n",
            r.run,
            r.time_gyr,
            r.escaped,
            r.ci68.0,
            r.ci68.1,
            f(r.j_fp),
            r.j_fp_verdict(),
            f(r.free_series),
            r.free_series_verdict()
        ));
    }
    out
}

/// Where each prediction agrees with the measurement and where it fails, in words, from the
/// verdicts: per prediction, the (run, time) points it agrees at and those it over- or
/// underpredicts.
pub fn mc_verdict_summary(v: &[McVerdict]) -> Vec<String> {
    let mut lines = Vec::new();
    for (name, pick) in [
        (
            "J Fokker-Planck",
            (&|r: &McVerdict| r.j_fp_verdict()) as &dyn Fn(&McVerdict) -> &'static str,
        ),
        ("free series", &|r: &McVerdict| r.free_series_verdict()),
    ] {
        let group = |want: &str| -> Vec<String> {
            v.iter()
                .filter(|r| pick(r) == want)
                .map(|r| format!("{} at {:.1} Gyr", r.run, r.time_gyr))
                .collect()
        };
        let (agree, over, under) = (
            group("agrees"),
            group("overpredicts"),
            group("underpredicts"),
        );
        let n = agree.len() + over.len() + under.len();
        let list = |l: &[String]| {
            if l.is_empty() {
                "none".to_string()
            } else {
                l.join("; ")
            }
        };
        lines.push(format!(
            "{name}: agrees within the 68% interval at {} of {n} points ({}); overpredicts at {}; \
             underpredicts at {}.",
            agree.len(),
            list(&agree),
            list(&over),
            list(&under)
        ));
    }
    lines
}

/// The rare-event run as Markdown: the class, lambda T and the truncation bound, then per k the
/// Poisson weight and P(escape | k) at the last output time with its 68% interval, then the
/// recombination beside the unconditioned run at that time.
pub fn rare_event_markdown(r: &super::rare::RareEventsReport) -> String {
    let last = r.times_gyr.len().saturating_sub(1);
    let t = r.times_gyr.get(last).copied().unwrap_or(f64::NAN);
    let mut out = format!(
        "Class {:e} <= M <= {:e} M_sun, {} <= b < {} kpc: lambda = {:.4} per star per Gyr, \
         lambda T = {:.3} over {} Gyr, truncation bound {:.1e}; {} stars per k.\n\n\
         | k | Pois(k; lambda T) | P(escape by {t:.1} Gyr \\| k) [68% CI] |\n|---|---|---|\n",
        r.mass_min_msun,
        r.mass_max_msun,
        r.impact_parameter_min_kpc,
        r.impact_parameter_max_kpc,
        r.class_rate_per_gyr,
        r.expected_class_encounters,
        r.duration_gyr,
        r.truncation_bound,
        r.stars_per_ensemble
    );
    for e in &r.ensembles {
        let (Some(p), Some(ci)) = (
            e.escaped_fraction.get(last),
            e.escaped_fraction_ci68.get(last),
        ) else {
            continue;
        };
        out.push_str(&format!(
            "| {} | {:.3e} | {} {} |\n",
            e.k,
            e.poisson_weight,
            stat_cell(*p, |p| format!("{p:.4}")),
            ci.map_or(String::new(), |[lo, hi]| format!("[{lo:.4}, {hi:.4}]"))
        ));
    }
    let at = |v: &[f64]| v.get(last).copied().unwrap_or(f64::NAN);
    let at_stat = |v: &[Stat], digits: usize| {
        v.get(last)
            .map_or("n/a".into(), |s| stat_cell(*s, |x| format!("{x:.digits$}")))
    };
    out.push_str(&format!(
        "\nAt {t:.1} Gyr the recombination sum_k Pois(k; lambda T) P(escape | k) is {:.4} +- {} \
         against the unconditioned run's {:.4} +- {} (difference {} combined standard errors).\n",
        at(&r.recombined_escaped_fraction),
        at_stat(&r.recombined_escaped_fraction_stderr, 4),
        at(&r.unconditioned_escaped_fraction),
        at_stat(&r.unconditioned_escaped_fraction_stderr, 4),
        at_stat(&r.recombined_minus_unconditioned_over_stderr, 2)
    ));
    out
}
