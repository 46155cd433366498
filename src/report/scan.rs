//! `erasure scan`: a parameter scan is the product of overrides of a base
//! scenario (`--vary KEY=V1,V2,...`, repeatable), one Monte Carlo run per product point, and a
//! typed summary per point built from the reports that already exist, with no physics
//! recomputed here:
//!
//! - D_II, t_diff and the analytic D the measured one is compared with are the run's own
//!   ([`RunSummary`]: `d_analytic` and `diffusion_time` of the run's kick model, `kick`;
//!   t_diff = (2 Delta I_half)^2 / (2 D_II), paper `sec:many_subhaloes`);
//! - the erasure mass is [`super::analytic()`]'s (`erasure_mass_msun`: the upper subhalo mass
//!   at which t_diff(<M) of the paper's fixed-centre model falls to the bar age; None when it
//!   never does up to `mass_max_msun`);
//! - the escaped fraction at the last output time with its Clopper-Pearson 68% interval, and
//!   the measured D = <X^2>/(2t) with its chi-squared 68% interval, are the last entry of the
//!   run's time series (`montecarlo::statistics::TimeSample`).
//!
//! # Order and failure
//! [`plan`] applies and validates every point's overrides and builds every point's run setup
//! before any point runs, so a bad value at point 7 is reported (naming the point, the key and
//! the value, through the scenario's own error) before point 1 starts. A point whose run then
//! fails stops the scan with an error naming the point; the command writes no file.
//!
//! # Points and their order
//! Point `i` of a scan with axes (k_1: n_1 values, ..., k_m: n_m values) is the row-major
//! (C order, the last axis fastest) index of the value indices: for `--vary a=1,2 --vary
//! b=x,y` the points are (a=1, b=x), (a=1, b=y), (a=2, b=x), (a=2, b=y). The overrides of a
//! point are applied on top of the base scenario (which already has the command's `--set`
//! overrides), so a point's run is the run `erasure run --set ... --set k_1=v_1 ...` would
//! make, bit for bit (`cli/tests/cli/scan.rs`).
//!
//! # Distributing points (MPI)
//! Points are independent: [`ScanPlan::run_point`] runs point `i` alone (all threads, the
//! same bits for any thread count, as `erasure run`) and returns its typed [`PointResult`];
//! [`assemble`] puts the results, in point order, into the [`ScanResult`]. Under MPI
//! (`commands::mpi`) a rank other than the one that assembles runs its points with
//! [`ScanPlan::run_point_share`], which gives what crosses ranks, a [`PointShare`] (the point's
//! erasure mass and its ensemble accumulator, `montecarlo::accumulate::EnsembleAccumulator`,
//! plain serialisable data), and the assembling rank turns it into the point's
//! [`PointResult`] with [`ScanPlan::point_result`], which rebuilds the run summary with
//! [`super::run::summarise_accumulator`] (the predictions and the sampler's diagnostics computed
//! again from the point's setup: the bits of [`super::run::run_scenario`]'s summary, as for
//! `erasure merge`).

use super::ReportError;
use super::finite;
use super::run::{RunOutput, run_scenario, setup, summarise_accumulator};
use crate::montecarlo::accumulate::EnsembleAccumulator;
use crate::montecarlo::statistics::{Counted, NotAvailable, Stat};
use crate::montecarlo::summary::{RunSetup, RunSummary};
use crate::scenario::{Override, Scenario, ScenarioError};
use crate::units;
use serde::{Deserialize, Serialize};

/// A scan of more points than this needs the user's confirmation (`erasure scan --yes`): a
/// product typed by mistake (`--vary a=1,...,50 --vary b=1,...,50`) is 2500 runs.
pub const MAX_POINTS_UNCONFIRMED: u64 = 100;

/// No scan has more points than this, confirmed or not: every point's scenario and result are
/// held until the one file is written, and the file has a group per point.
pub const MAX_POINTS: u64 = 100_000;

/// A scan whose total expected work (encounters plus pendulum steps over all points, see
/// [`PlannedPoint::work`]) is above this needs the user's confirmation: the limit of one
/// `erasure run` (`scenario::limits::MAX_RUN_WORK`, about 16 days of one core).
pub const MAX_WORK_UNCONFIRMED: f64 = crate::scenario::limits::MAX_RUN_WORK;

/// One varied key and the values it takes, in the order given.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScanAxis {
    /// `seed` or `section.key`, as `--set` takes it.
    pub key: String,
    /// TOML values (JSON: the same value; TOML has no null, so every value is a JSON value).
    pub values: Vec<toml::Value>,
}

/// Why a scan could not be planned or run.
#[derive(Debug, thiserror::Error)]
pub enum ScanError {
    #[error("nothing to scan: give at least one --vary KEY=V1,V2,...")]
    NoAxes,
    #[error("--vary {key}: no values (expected {key}=V1,V2,...)")]
    NoValues { key: String },
    #[error("--vary {key}: this key is varied twice; give all its values in one --vary")]
    DuplicateKey { key: String },
    #[error("--vary {key}: this key is also fixed by --set {key}=...; set it or vary it, not both")]
    AlsoSet { key: String },
    #[error(
        "the scan has {points} points, more than the {MAX_POINTS} any scan may have; split it into several scans"
    )]
    TooManyPoints { points: String },
    #[error("scan point {} of {count} (index {index}: {overrides}): the scenario is invalid", .index + 1)]
    InvalidPoint {
        index: usize,
        count: usize,
        overrides: String,
        #[source]
        source: Box<ScenarioError>,
    },
    #[error(
        "scan point {} of {count} (index {index}: {overrides}): the scenario has a [rare_events] section, but a scan runs the ordinary ensembles only; remove the section, or run the point as its own `erasure run`",
        .index + 1
    )]
    RareEvents {
        index: usize,
        count: usize,
        overrides: String,
    },
    #[error("scan point {} of {count} (index {index}: {overrides}): {stage}", .index + 1)]
    PointFailed {
        index: usize,
        count: usize,
        overrides: String,
        stage: &'static str,
        #[source]
        source: Box<ReportError>,
    },
}

/// The axes of a scan, checked: at least one, none empty, no key twice.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScanDefinition {
    pub axes: Vec<ScanAxis>,
}

impl ScanDefinition {
    /// The axes, refused if there are none, one has no value, or a key is varied twice.
    pub fn new(axes: Vec<ScanAxis>) -> Result<Self, ScanError> {
        if axes.is_empty() {
            return Err(ScanError::NoAxes);
        }
        for (k, axis) in axes.iter().enumerate() {
            if axis.values.is_empty() {
                return Err(ScanError::NoValues {
                    key: axis.key.clone(),
                });
            }
            if axes[..k].iter().any(|a| a.key == axis.key) {
                return Err(ScanError::DuplicateKey {
                    key: axis.key.clone(),
                });
            }
        }
        Ok(Self { axes })
    }

    /// The number of product points, or None if it does not fit in a u64.
    pub fn point_count(&self) -> Option<u64> {
        self.axes
            .iter()
            .try_fold(1u64, |n, a| n.checked_mul(a.values.len() as u64))
    }

    /// The overrides of point `index` (module docs: row-major, the last axis fastest), in the
    /// order of the axes.
    pub fn overrides(&self, index: usize) -> Vec<Override> {
        let mut rest = index;
        let mut picked: Vec<Override> = self
            .axes
            .iter()
            .rev()
            .map(|a| {
                let n = a.values.len();
                let value = a.values[rest % n].clone();
                rest /= n;
                (a.key.clone(), value)
            })
            .collect();
        picked.reverse();
        picked
    }
}

/// Overrides as one line, `a = 1, b = "x"` (TOML values), for messages and attributes.
pub fn overrides_text(overrides: &[Override]) -> String {
    overrides
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// One point, validated and ready to run.
pub struct PlannedPoint {
    pub index: usize,
    pub overrides: Vec<Override>,
    /// The base scenario with the point's overrides, validated.
    pub scenario: Scenario,
    pub setup: RunSetup,
    /// The expected work of the run, as `scenario::limits` counts it: stars x (Gamma x
    /// duration + duration / tau_lib x steps_per_libration), Gamma = N_loc <u> pi b_max^2 the
    /// rate of all encounters (the hybrid sampler samples fewer of them one by one, so this is
    /// an upper figure for it).
    pub work: f64,
}

/// Every point of a scan, validated.
pub struct ScanPlan {
    pub definition: ScanDefinition,
    /// Where the base scenario came from (a path or `<embedded fiducial>`).
    pub scenario_source: String,
    pub points: Vec<PlannedPoint>,
}

/// Apply and validate every point's overrides on `base` and build every point's run setup
/// (module docs: nothing runs until every point is valid). Refuses more than [`MAX_POINTS`].
pub fn plan(base: &Scenario, definition: ScanDefinition) -> Result<ScanPlan, ScanError> {
    let count = match definition.point_count() {
        Some(n) if n <= MAX_POINTS => n as usize,
        n => {
            return Err(ScanError::TooManyPoints {
                points: n.map_or_else(|| "more than 2^64".into(), |n| n.to_string()),
            });
        }
    };
    let mut points = Vec::with_capacity(count);
    for index in 0..count {
        let overrides = definition.overrides(index);
        let scenario =
            base.with_overrides(&overrides)
                .map_err(|source| ScanError::InvalidPoint {
                    index,
                    count,
                    overrides: overrides_text(&overrides),
                    source: Box::new(source),
                })?;
        // A point's group holds the ordinary run only: a silently dropped section would be lost.
        if scenario.rare_events.is_some() {
            return Err(ScanError::RareEvents {
                index,
                count,
                overrides: overrides_text(&overrides),
            });
        }
        let setup = setup(&scenario).map_err(|source| ScanError::PointFailed {
            index,
            count,
            overrides: overrides_text(&overrides),
            stage: "cannot set up its run",
            source: Box::new(source),
        })?;
        let e = &setup.spec;
        let encounters = setup.population.encounter_rate(setup.resonance.radius) * e.duration;
        let steps =
            e.duration / setup.resonance.libration_period() * setup.steps_per_libration as f64;
        let work = e.stars as f64 * (encounters + steps);
        points.push(PlannedPoint {
            index,
            overrides,
            scenario,
            setup,
            work,
        });
    }
    Ok(ScanPlan {
        definition,
        scenario_source: base.source.clone(),
        points,
    })
}

/// One varied key's value at a point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScanValue {
    pub key: String,
    pub value: toml::Value,
}

/// The summary of one point (external units; module docs say where each number comes from). Its
/// serde form writes a statistic that is not available as null with a `<key>_na_reason`
/// (`report::na`).
#[derive(Clone, Debug, PartialEq)]
pub struct ScanPoint {
    /// The point's index (row-major over the axes, module docs).
    pub index: usize,
    /// The varied keys' values at this point, in the order of the axes.
    pub values: Vec<ScanValue>,
    pub seed: u64,
    pub stars: u64,
    /// The run's kick model: "fixed_centre" or "tidal".
    pub kick: &'static str,
    /// The analytic D_II of the run's kick model over the mass range, kpc^2 (km/s)^2 / Gyr.
    pub d_ii_analytic_kpc2_km2_s2_per_gyr: f64,
    /// t_diff = (2 Delta I_half)^2 / (2 D_II) with that D_II, Gyr (None where D_II vanishes).
    pub t_diff_gyr: Option<f64>,
    /// The erasure mass of `erasure analytic` (the paper's fixed-centre model), M_sun; None
    /// when t_diff(<M) stays above the bar age up to mass_max.
    pub erasure_mass_msun: Option<f64>,
    /// The last output time of the run, Gyr.
    pub last_time_gyr: f64,
    /// The escaped fraction (first passage over the separatrix) at `last_time_gyr`.
    pub escaped_fraction: f64,
    /// Its Clopper-Pearson 68% interval [lo, hi] (None only without stars).
    pub escaped_fraction_ci68: Option<[f64; 2]>,
    /// The measured D = <X^2>/(2t) at `last_time_gyr`, kpc^2 (km/s)^2 / Gyr (None without a
    /// kick yet).
    pub d_ii_measured_kpc2_km2_s2_per_gyr: Option<f64>,
    /// Its chi-squared 68% interval [lo, hi], same unit (not available without a kick).
    pub d_ii_measured_ci68_kpc2_km2_s2_per_gyr: Stat<[f64; 2]>,
}

impl Serialize for ScanPoint {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = serializer.serialize_map(None)?;
        m.serialize_entry("index", &self.index)?;
        m.serialize_entry("values", &self.values)?;
        m.serialize_entry("seed", &self.seed)?;
        m.serialize_entry("stars", &self.stars)?;
        m.serialize_entry("kick", &self.kick)?;
        m.serialize_entry(
            "d_ii_analytic_kpc2_km2_s2_per_gyr",
            &self.d_ii_analytic_kpc2_km2_s2_per_gyr,
        )?;
        m.serialize_entry("t_diff_gyr", &self.t_diff_gyr)?;
        m.serialize_entry("erasure_mass_msun", &self.erasure_mass_msun)?;
        m.serialize_entry("last_time_gyr", &self.last_time_gyr)?;
        m.serialize_entry("escaped_fraction", &self.escaped_fraction)?;
        m.serialize_entry("escaped_fraction_ci68", &self.escaped_fraction_ci68)?;
        m.serialize_entry(
            "d_ii_measured_kpc2_km2_s2_per_gyr",
            &self.d_ii_measured_kpc2_km2_s2_per_gyr,
        )?;
        let key = "d_ii_measured_ci68_kpc2_km2_s2_per_gyr";
        let ci = self.d_ii_measured_ci68_kpc2_km2_s2_per_gyr;
        m.serialize_entry(key, &ci.ok())?;
        if let Err(reason) = ci {
            m.serialize_entry(&super::na::reason_key(key), &reason.to_string())?;
        }
        m.end()
    }
}

/// What running one point gives: its summary row and the whole run summary (for the file).
pub struct PointResult {
    pub point: ScanPoint,
    pub summary: RunSummary,
}

impl ScanPlan {
    /// The number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the plan has no point (never true for a plan from [`plan`]).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The expected work of all points (encounters plus pendulum steps, [`PlannedPoint::work`]).
    pub fn total_work(&self) -> f64 {
        self.points.iter().map(|p| p.work).sum()
    }

    /// Run point `index` alone: its analytic report (for the erasure mass), then its ensemble
    /// on `threads` threads (None: rayon's default; the bits do not depend on it), `progress`
    /// called once per finished star.
    pub fn run_point(
        &self,
        index: usize,
        threads: Option<usize>,
        progress: &(dyn Fn() + Sync),
    ) -> Result<PointResult, ScanError> {
        let (erasure_mass_msun, RunOutput { summary, .. }) =
            self.run_whole(index, threads, progress)?;
        Ok(self.point_summary(index, erasure_mass_msun, summary))
    }

    /// Run point `index` as [`ScanPlan::run_point`] does, but keep what another process needs
    /// to rebuild its result ([`ScanPlan::point_result`]): the erasure mass and the ensemble's
    /// accumulator. For a distributed scan (module docs).
    pub fn run_point_share(
        &self,
        index: usize,
        threads: Option<usize>,
        progress: &(dyn Fn() + Sync),
    ) -> Result<PointShare, ScanError> {
        let (erasure_mass_msun, RunOutput { accumulator, .. }) =
            self.run_whole(index, threads, progress)?;
        Ok(PointShare {
            index,
            erasure_mass_msun,
            accumulator,
        })
    }

    /// Point `index`'s analytic erasure mass and its whole run, failures naming the point.
    fn run_whole(
        &self,
        index: usize,
        threads: Option<usize>,
        progress: &(dyn Fn() + Sync),
    ) -> Result<(Option<f64>, RunOutput), ScanError> {
        let p = &self.points[index];
        let analytic =
            super::analytic(&p.scenario).map_err(|e| self.failed(index, "analytic model", e))?;
        let output = run_scenario(&p.setup, threads, false, progress)
            .map_err(|e| self.failed(index, "its run failed", e))?;
        Ok((analytic.erasure_mass_msun, output))
    }

    /// The [`PointResult`] of a [`PointShare`] of this plan: the run summary rebuilt from the
    /// accumulator ([`super::run::summarise_accumulator`], the bits of the summary
    /// [`ScanPlan::run_point`] makes). Refused if the share is not of a point of this plan or
    /// does not cover all its stars.
    pub fn point_result(&self, share: PointShare) -> Result<PointResult, String> {
        let Some(p) = self.points.get(share.index) else {
            return Err(format!(
                "a share of point index {} of a scan of {} points",
                share.index,
                self.len()
            ));
        };
        let stars = p.setup.spec.stars;
        if share.accumulator.stars != (0..stars) {
            return Err(format!(
                "the share of scan point {} covers the stars {:?}, not 0..{stars}",
                share.index + 1,
                share.accumulator.stars
            ));
        }
        let summary = summarise_accumulator(&p.setup, &share.accumulator);
        Ok(self.point_summary(share.index, share.erasure_mass_msun, summary))
    }

    fn failed(&self, index: usize, stage: &'static str, source: ReportError) -> ScanError {
        ScanError::PointFailed {
            index,
            count: self.len(),
            overrides: overrides_text(&self.points[index].overrides),
            stage,
            source: Box::new(source),
        }
    }

    /// Point `index`'s summary row from its run summary and erasure mass (copied, none
    /// recomputed: module docs).
    fn point_summary(
        &self,
        index: usize,
        erasure_mass_msun: Option<f64>,
        summary: RunSummary,
    ) -> PointResult {
        let p = &self.points[index];
        let per_gyr = units::per_time_unit_to_per_gyr;
        let pair = |i: crate::montecarlo::statistics::Interval, factor: f64| {
            [i.lo * factor, i.hi * factor]
        };
        let last = summary.series.last();
        let point = ScanPoint {
            index,
            values: p
                .overrides
                .iter()
                .map(|(key, value)| ScanValue {
                    key: key.clone(),
                    value: value.clone(),
                })
                .collect(),
            seed: summary.seed,
            stars: summary.stars,
            kick: summary.kick.as_kick_str(),
            d_ii_analytic_kpc2_km2_s2_per_gyr: per_gyr(summary.d_analytic),
            t_diff_gyr: finite(units::to_gyr(summary.diffusion_time)),
            erasure_mass_msun,
            last_time_gyr: last.map_or(0.0, |s| units::to_gyr(s.time)),
            escaped_fraction: last.map_or(0.0, |s| s.escaped.value),
            escaped_fraction_ci68: last.map(|s| pair(s.escaped_ci68, 1.0)),
            d_ii_measured_kpc2_km2_s2_per_gyr: last
                .and_then(|s| finite(per_gyr(s.diffusion.value))),
            d_ii_measured_ci68_kpc2_km2_s2_per_gyr: last
                .ok_or(NotAvailable::too_few(0, 1, Counted::Stars))
                .and_then(|s| s.diffusion_ci68)
                .map(|i| pair(i, per_gyr(1.0))),
        };
        PointResult { point, summary }
    }
}

/// What a rank sends for one point of a distributed scan ([`ScanPlan::run_point_share`]):
/// exact data (floats as their bits in a binary encoding), from which
/// [`ScanPlan::point_result`] rebuilds the point's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointShare {
    /// The point's index in the plan.
    pub index: usize,
    /// The analytic report's erasure mass, M_sun ([`ScanPoint::erasure_mass_msun`]).
    pub erasure_mass_msun: Option<f64>,
    /// The accumulator of all the point's stars.
    pub accumulator: EnsembleAccumulator,
}

/// The scan's report: its definition and one summary per point (the `erasure scan --json`
/// object beside its provenance).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScanResult {
    /// The base scenario's source (its resolved TOML is the provenance's `scenario_toml`).
    pub scenario_source: String,
    /// The varied keys and their values.
    pub vary: Vec<ScanAxis>,
    /// The number of points, the product of the axes' lengths.
    pub point_count: usize,
    /// The expected work of the whole scan (encounters plus pendulum steps).
    pub expected_encounters_plus_steps: f64,
    pub points: Vec<ScanPoint>,
}

/// The scan's report from every point's result in point order, and the run summaries in the
/// same order (what the HDF5 file's groups hold).
pub fn assemble(plan: &ScanPlan, results: Vec<PointResult>) -> (ScanResult, Vec<RunSummary>) {
    let (points, summaries): (Vec<ScanPoint>, Vec<RunSummary>) =
        results.into_iter().map(|r| (r.point, r.summary)).unzip();
    (
        ScanResult {
            scenario_source: plan.scenario_source.clone(),
            vary: plan.definition.axes.clone(),
            point_count: plan.len(),
            expected_encounters_plus_steps: plan.total_work(),
            points,
        },
        summaries,
    )
}

/// Every point of `plan`, one after another ([`ScanPlan::run_point`]), then [`assemble`];
/// `progress(i)` is called once per finished star of point i.
pub fn scan(
    plan: &ScanPlan,
    threads: Option<usize>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(ScanResult, Vec<RunSummary>), ScanError> {
    let results = (0..plan.len())
        .map(|i| plan.run_point(i, threads, &|| progress(i)))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(assemble(plan, results))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(key: &str, values: &[i64]) -> ScanAxis {
        ScanAxis {
            key: key.into(),
            values: values.iter().map(|&v| toml::Value::Integer(v)).collect(),
        }
    }

    #[test]
    fn points_are_row_major_with_the_last_axis_fastest() {
        let d = ScanDefinition::new(vec![axis("a", &[1, 2]), axis("b", &[10, 20, 30])]).unwrap();
        assert_eq!(d.point_count(), Some(6));
        let shown: Vec<String> = (0..6).map(|i| overrides_text(&d.overrides(i))).collect();
        assert_eq!(
            shown,
            [
                "a = 1, b = 10",
                "a = 1, b = 20",
                "a = 1, b = 30",
                "a = 2, b = 10",
                "a = 2, b = 20",
                "a = 2, b = 30"
            ]
        );
    }

    #[test]
    fn empty_duplicate_and_missing_axes_are_refused() {
        assert!(matches!(
            ScanDefinition::new(vec![]),
            Err(ScanError::NoAxes)
        ));
        assert!(matches!(
            ScanDefinition::new(vec![axis("a", &[])]),
            Err(ScanError::NoValues { .. })
        ));
        assert!(matches!(
            ScanDefinition::new(vec![axis("a", &[1]), axis("a", &[2])]),
            Err(ScanError::DuplicateKey { .. })
        ));
        let huge = ScanDefinition::new((0..9).map(|k| axis(&format!("k{k}"), &[0; 200])).collect())
            .unwrap();
        assert_eq!(huge.point_count(), None);
    }

    #[test]
    fn a_bad_value_at_a_late_point_is_refused_before_anything_runs() {
        let base = crate::scenario::load(None).unwrap();
        let d = ScanDefinition::new(vec![ScanAxis {
            key: "ensemble.stars".into(),
            values: vec![toml::Value::Integer(3), toml::Value::Integer(-5)],
        }])
        .unwrap();
        let error = plan(&base, d).err().expect("stars = -5 is refused");
        let text = format!("{error}: {}", std::error::Error::source(&error).unwrap());
        assert!(text.contains("scan point 2 of 2 (index 1"), "{text}");
        assert!(text.contains("ensemble.stars"), "{text}");
        assert!(text.contains("-5"), "{text}");
    }
}
