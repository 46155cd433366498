//! Scenario fuzzer: every value the scenario validator accepts gives finite numbers in every
//! output of every command, and every value it refuses is refused naming its key.
//!
//! # What it draws
//! A seeded generator (`rand_pcg::Pcg64`, seed [`SEED`]) draws each case as one command and
//! one to four keys of [`KEYS`] set at once (each key at most once), on top of a cheap base
//! ([`CHEAP`]: 4 stars over 20 Myr, a 0.3-Gyr flyby with one slow angle, a 1 x 1 x 1
//! kick-response grid of 2 flybys). A float key's value is, with equal odds, one of
//! - an edge of its accepted range (the library's own bound constants where it has them:
//!   the bound itself, and one ulp inside and outside),
//! - a subnormal (5e-324, 1e-320, 1e-310) or the smallest normal double,
//! - a huge value (1e300, 1e308, `f64::MAX`),
//! - a log-uniform value over [1e-300, 1e300], or within 10^-3..10^3 of the key's default,
//! - zero, a negative value, NaN or infinity (these must be refused, naming the key);
//!
//! an integer key's value is 0, 1, 2, a value near its bounds or a negative one, and a text
//! key's one of its choices or a word it does not know. The command is `analytic`, a small
//! `run`, `flyby`, `ferrers-fit`, `kick-response` or a two-point `scan` varying one of the
//! drawn keys, each through the library function the command calls (`erasure::report`).
//!
//! # What it asserts
//! Per case, inside `catch_unwind` (a panic is reported with the case's keys and values):
//! - a refusal names a key that the case set: the scenario error's `key` (or, for an error of
//!   a report after validation, its text) is one of the case's keys;
//! - an accepted scenario's report has no NaN or infinity anywhere: the report is walked by a
//!   checking `serde::Serializer` (`common::finite`), which records the path of every
//!   non-finite float (checking the JSON would not do: serde_json writes NaN as null); the run
//!   summary, which is not `Serialize`, by its `{:#?}` dump; and the text table the command
//!   prints, where the library has it (`erasure::output::table`, `scan_table`; the run's table
//!   is built in the binary from the summary checked here), for the words NaN and inf.
//!
//! A case whose expected work is above a small budget ([`MAX_RUN_WORK`], or a flyby or
//! kick-response grid larger than the cheap base's) is validated but not run, and counted.
//!
//! # How many cases
//! In CI: [`CI_CASES`] cases at the fixed seed, about 10 s with the test profile on one core
//! (each case a few ms to 0.2 s). The long run is the same test with more cases (and any
//! seed), `validation/README.md`:
//! `ERASURE_FUZZ_CASES=5000 ERASURE_FUZZ_SEED=7 cargo test --locked --test scenario_fuzz -- --nocapture`.
//!
//! Every failure the fuzzer found became a case of
//! `reproduced_and_fuzzer_found_scenarios_are_refused_naming_the_key_or_finite`, with what
//! must happen: refused naming a given key, or finite output.

mod common;

use common::finite::{non_finite_debug_fields, non_finite_lines, non_finite_paths};
use erasure::report::{self, ferrers_fit::FitOptions, scan};
use erasure::scenario::{self, Scenario, ScenarioError};
use rand::RngExt;
use std::panic::{AssertUnwindSafe, catch_unwind};
use toml::Value;

/// The CI run's seed.
const SEED: u64 = 20_261_225;

/// Cases in CI (a few seconds; `ERASURE_FUZZ_CASES` raises it).
const CI_CASES: usize = 120;

/// At most this many expected encounters plus pendulum steps in a fuzzed run (or per scan
/// point): ~20 ms.
const MAX_RUN_WORK: f64 = 3e5;

/// The cheap base every case starts from.
const CHEAP: &[(&str, &str)] = &[
    ("ensemble.stars", "4"),
    ("ensemble.duration_gyr", "0.02"),
    // building the hybrid's tables takes ~0.1 s, longer than 4 exact stars over 20 Myr
    ("ensemble.sampler", "\"exact\""),
    ("flyby.duration_gyr", "0.3"),
    ("flyby.encounter_time_gyr", "0.1"),
    ("flyby.slow_angles", "1"),
    ("flyby.delays_gyr", "[0.0, 0.025]"),
    ("flyby.reference_delay_gyr", "0.025"),
    ("flyby.tolerance", "1e-9"),
    ("kick_response.masses", "1"),
    ("kick_response.impact_parameters", "1"),
    ("kick_response.speeds", "1"),
    ("kick_response.samples", "2"),
    ("kick_response.crossing_times", "8"),
];

/// How a key's values are drawn.
#[derive(Clone, Copy, Debug)]
enum Kind {
    /// A float with its default and its accepted range's ends (None: no bound on that side
    /// besides the sign the validator asks for).
    Float {
        default: f64,
        lo: Option<f64>,
        hi: Option<f64>,
    },
    /// An integer with its accepted range.
    Int { lo: i64, hi: i64 },
    /// A text key and its choices.
    Text(&'static [&'static str]),
}

const fn float(default: f64) -> Kind {
    Kind::Float {
        default,
        lo: None,
        hi: None,
    }
}

const fn bounded(default: f64, lo: f64, hi: f64) -> Kind {
    Kind::Float {
        default,
        lo: Some(lo),
        hi: Some(hi),
    }
}

use erasure::scenario::bounds as b;

/// The keys the fuzzer sets (every `[galaxy]`, `[bar]`, `[subhaloes]`, `[ensemble]` key, the
/// single flyby's and the kick-response grid's; not the flyby-grid and -map keys, whose
/// commands are too slow for a fuzzer case).
const KEYS: &[(&str, Kind)] = &[
    (
        "galaxy.circular_velocity_km_s",
        bounded(230.0, 0.0, b::SPEED_OF_LIGHT_KM_S),
    ),
    ("galaxy.core_radius_kpc", float(0.1)),
    ("bar.pattern_speed_km_s_kpc", float(35.0)),
    ("bar.strength", bounded(0.02, b::BAR_STRENGTH_MIN, 1.0)),
    ("bar.scale_length_kpc", float(1.6)),
    (
        "bar.normalisation",
        Kind::Text(&["corotation", "as_printed"]),
    ),
    ("bar.model", Kind::Text(&["analytic", "ferrers"])),
    (
        "bar.ferrers_mass_msun",
        bounded(1.4e9, b::FERRERS_MASS_RANGE.0, b::FERRERS_MASS_RANGE.1),
    ),
    (
        "bar.ferrers_semi_major_axis_kpc",
        bounded(3.5, b::FERRERS_AXIS_RANGE.0, b::FERRERS_AXIS_RANGE.1),
    ),
    (
        "bar.ferrers_axis_ratio_y",
        bounded(0.4, b::FERRERS_AXIS_RATIO_MIN, 1.0),
    ),
    (
        "bar.ferrers_axis_ratio_z",
        bounded(0.2857, b::FERRERS_AXIS_RATIO_MIN, 0.4),
    ),
    ("bar.vertical_taper_kpc", float(1.0)),
    ("resonance.n_r", Kind::Int { lo: -3, hi: 3 }),
    ("resonance.n_phi", Kind::Int { lo: 1, hi: 6 }),
    ("subhaloes.profile", Kind::Text(&["plummer", "hernquist"])),
    ("subhaloes.scale_radius_at_1e8_kpc", float(1.62)),
    ("subhaloes.scale_radius_factor", float(1.0)),
    (
        "subhaloes.mass_min_msun",
        bounded(1e5, scenario::MASS_RANGE.0, scenario::MASS_RANGE.1),
    ),
    (
        "subhaloes.mass_max_msun",
        bounded(1e10, scenario::MASS_RANGE.0, scenario::MASS_RANGE.1),
    ),
    ("subhaloes.mass_function_amplitude_per_msun", float(3.26e-5)),
    ("subhaloes.mass_function_pivot_msun", float(2.52e7)),
    ("subhaloes.mass_function_slope", float(1.9)),
    ("subhaloes.wdm_mass_kev", float(3.0)),
    ("subhaloes.wdm_suppression_exponent", float(1.3)),
    ("subhaloes.density_scale", float(1.0)),
    (
        "subhaloes.velocity_dispersion_km_s",
        bounded(200.0, 0.0, b::SPEED_OF_LIGHT_KM_S),
    ),
    (
        "subhaloes.star_speed_km_s",
        bounded(230.0, 0.0, b::SPEED_OF_LIGHT_KM_S),
    ),
    ("subhaloes.max_impact_parameter_kpc", float(210.0)),
    ("subhaloes.host_r200_kpc", float(210.0)),
    (
        "subhaloes.einasto_alpha",
        bounded(0.678, b::EINASTO_ALPHA_RANGE.0, b::EINASTO_ALPHA_RANGE.1),
    ),
    (
        "subhaloes.einasto_r_minus2_over_r200",
        bounded(
            0.81,
            b::EINASTO_R_MINUS2_RANGE.0,
            b::EINASTO_R_MINUS2_RANGE.1,
        ),
    ),
    (
        "subhaloes.radial_normalisation",
        Kind::Text(&["within_r200", "all_space"]),
    ),
    ("subhaloes.kick", Kind::Text(&["fixed_centre", "tidal"])),
    ("ensemble.stars", Kind::Int { lo: 4, hi: 6 }),
    ("ensemble.mode", Kind::Text(&["pendulum", "free"])),
    (
        "ensemble.initial",
        Kind::Text(&["centre", "island", "orbit"]),
    ),
    ("ensemble.libration_amplitude", bounded(0.5, 0.0, 1.0)),
    (
        "ensemble.duration_gyr",
        bounded(0.02, b::DURATION_MIN_GYR, 8.0),
    ),
    (
        "ensemble.steps_per_libration",
        Kind::Int { lo: 8, hi: 1 << 20 },
    ),
    ("ensemble.sampler", Kind::Text(&["exact", "hybrid"])),
    (
        "ensemble.weak_kick_limit",
        bounded(0.02, b::WEAK_KICK_LIMIT_MIN, 1.0),
    ),
    (
        "flyby.subhalo_mass_msun",
        bounded(1e8, scenario::MASS_RANGE.0, scenario::MASS_RANGE.1),
    ),
    ("flyby.impact_parameter_kpc", float(1.62)),
    (
        "flyby.subhalo_speed_km_s",
        bounded(200.0, 0.0, b::SPEED_OF_LIGHT_KM_S),
    ),
    ("flyby.geometry", Kind::Text(&["vertical", "in_plane"])),
    ("flyby.frame", Kind::Text(&["inertial", "galactic_centre"])),
    ("flyby.speed_offset_km_s", float(10.0)),
    (
        "kick_response.mass_min_msun",
        bounded(1e8, scenario::MASS_RANGE.0, scenario::MASS_RANGE.1),
    ),
    (
        "kick_response.mass_max_msun",
        bounded(1e10, scenario::MASS_RANGE.0, scenario::MASS_RANGE.1),
    ),
    ("kick_response.impact_parameter_min_kpc", float(1.0)),
    ("kick_response.speed_offset_km_s", float(0.0)),
    ("kick_response.tolerance", bounded(1e-8, 1e-14, 1e-4)),
];

/// Keys whose value changes a command's cost a lot: drawn values above the cheap base are
/// validated but not run (see [`too_costly`]).
fn too_costly(command: Command, s: &Scenario) -> bool {
    let f = &s.flyby;
    let k = &s.kick_response;
    match command {
        Command::Flyby => f.slow_angles > 1 || f.duration > erasure::units::from_gyr(0.31),
        Command::KickResponse => k.masses * k.impact_parameters * k.speeds * k.samples > 2,
        _ => false,
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Command {
    Analytic,
    Run,
    Flyby,
    FerrersFit,
    KickResponse,
    Scan,
}

const COMMANDS: [Command; 6] = [
    Command::Analytic,
    Command::Run,
    Command::Flyby,
    Command::FerrersFit,
    Command::KickResponse,
    Command::Scan,
];

/// How often each of [`COMMANDS`] is drawn, against its cost: `analytic` takes ~0.6 s (its
/// bar comparison fits a Ferrers bar) and a scan point runs `analytic` and a run, while a
/// small run, flyby or kick-response takes ~10-50 ms.
const COMMAND_WEIGHTS: [u32; 6] = [2, 3, 4, 2, 4, 1];

type Rng = erasure::rng::Pcg64;

fn pick<'a, T>(rng: &mut Rng, items: &'a [T]) -> &'a T {
    &items[rng.random_range(0..items.len())]
}

fn log_uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    (lo.ln() + (hi.ln() - lo.ln()) * rng.random::<f64>()).exp()
}

/// One ulp of `x` towards +inf (`up`) or -inf.
fn ulp_step(x: f64, up: bool) -> f64 {
    if up { x.next_up() } else { x.next_down() }
}

fn draw_float(rng: &mut Rng, default: f64, lo: Option<f64>, hi: Option<f64>) -> f64 {
    // out of 10: edges 2, subnormals 1, huge 1, log-uniform 1, near the default 4, refused 1
    match *pick(rng, &[0, 0, 1, 2, 3, 4, 4, 4, 4, 5]) {
        0 => {
            let edges: Vec<f64> = [lo, hi]
                .into_iter()
                .flatten()
                .flat_map(|e| [e, ulp_step(e, true), ulp_step(e, false)])
                .chain([f64::MIN_POSITIVE, 5e-324])
                .collect();
            *pick(rng, &edges)
        }
        1 => *pick(rng, &[5e-324, 1e-320, 1e-310, f64::MIN_POSITIVE, 1e-300]),
        2 => *pick(
            rng,
            &[1e300, 1e308, f64::MAX, hi.map_or(1e100, |h| h * 0.999)],
        ),
        3 => log_uniform(rng, 1e-300, 1e300),
        4 => default * 10f64.powf(rng.random_range(-3.0..3.0)),
        _ => *pick(
            rng,
            &[
                0.0,
                -default,
                -1e-320,
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ],
        ),
    }
}

fn draw_value(rng: &mut Rng, kind: Kind) -> Value {
    match kind {
        Kind::Float { default, lo, hi } => Value::Float(draw_float(rng, default, lo, hi)),
        Kind::Int { lo, hi } => {
            let choices = [lo, lo + 1, hi, hi + 1, lo - 1, 0, 1, 2, -1];
            Value::Integer(*pick(rng, &choices))
        }
        Kind::Text(choices) => {
            if rng.random_range(0..8) == 0 {
                Value::String("no_such_choice".into())
            } else {
                Value::String(pick(rng, choices).to_string())
            }
        }
    }
}

/// One fuzz case: the command and the keys set on top of [`CHEAP`].
#[derive(Clone, Debug)]
struct Case {
    command: Command,
    keys: Vec<(String, Value)>,
    /// For a scan: the second value of the first key (the first value is in `keys`).
    scan_second: Option<Value>,
}

impl Case {
    fn draw(rng: &mut Rng) -> Case {
        let total: u32 = COMMAND_WEIGHTS.iter().sum();
        let mut draw = rng.random_range(0..total);
        let mut index = 0;
        while draw >= COMMAND_WEIGHTS[index] {
            draw -= COMMAND_WEIGHTS[index];
            index += 1;
        }
        let command = COMMANDS[index];
        // one key in 4 of 10 cases, two in 3, three in 2, four in 1
        let n = *pick(rng, &[1, 1, 1, 1, 2, 2, 2, 3, 3, 4]);
        let mut keys: Vec<(String, Value)> = Vec::new();
        while keys.len() < n {
            let (key, kind) = *pick(rng, KEYS);
            if keys.iter().all(|(k, _)| k != key) {
                keys.push((key.to_string(), draw_value(rng, kind)));
            }
        }
        let scan_second = (command == Command::Scan).then(|| {
            let kind = KEYS.iter().find(|(k, _)| *k == keys[0].0).expect("a key").1;
            draw_value(rng, kind)
        });
        Case {
            command,
            keys,
            scan_second,
        }
    }

    fn shown(&self) -> String {
        let keys: Vec<String> = self
            .keys
            .iter()
            .map(|(k, v)| format!("--set {k}={}", toml_text(v)))
            .collect();
        let second = self.scan_second.as_ref().map_or(String::new(), |v| {
            format!(" (scan: {} also = {})", self.keys[0].0, toml_text(v))
        });
        format!("{:?} {}{second}", self.command, keys.join(" "))
    }
}

/// A value as `--set` takes it, floats the short way (`1e-300`, not 300 zeros).
fn toml_text(v: &Value) -> String {
    match v {
        Value::Float(x) if x.is_nan() => "nan".into(),
        Value::Float(x) => format!("{x:?}"),
        other => other.to_string(),
    }
}

/// What a case gave.
#[derive(Debug, PartialEq)]
enum Outcome {
    /// Refused, naming this key.
    Refused(String),
    /// Accepted and run: every number finite.
    Finite,
    /// Accepted, too costly to run here.
    Validated,
}

fn cheap_base() -> Scenario {
    let overrides: Vec<(String, Value)> = CHEAP
        .iter()
        .map(|(k, v)| {
            (
                k.to_string(),
                scenario::parse_assignment(&format!("{k}={v}")).unwrap().1,
            )
        })
        .collect();
    scenario::load(None)
        .unwrap()
        .with_overrides(&overrides)
        .expect("the cheap base is valid")
}

/// A scenario error's outcome: refused, naming a key the case set in the error's key or in
/// what it says is allowed (a derived bound names the others it depends on there).
fn refusal(error: &ScenarioError, set: &[String]) -> Result<Outcome, String> {
    let text = match error {
        ScenarioError::Invalid { error, .. } => {
            if error.allowed.is_empty() || error.value.is_empty() {
                return Err(format!(
                    "a refusal without value or allowed range: {error:?}"
                ));
            }
            if set.contains(&error.key) {
                return Ok(Outcome::Refused(error.key.clone()));
            }
            format!("{} {}", error.key, error.allowed)
        }
        ScenarioError::Parse { message, .. } => message.clone(),
        ScenarioError::Io { .. } => String::new(),
    };
    match set.iter().find(|k| text.contains(k.as_str())) {
        Some(key) => Ok(Outcome::Refused(key.clone())),
        None => Err(format!("refused without naming a key it set: {error}")),
    }
}

/// A report error after validation: its text must name a key the case set.
fn report_refusal(text: String, set: &[String]) -> Result<Outcome, String> {
    match set.iter().find(|k| text.contains(k.as_str())) {
        Some(key) => Ok(Outcome::Refused(key.clone())),
        None => Err(format!("a command failed on an accepted scenario: {text}")),
    }
}

fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(&format!(": {s}"));
        source = s.source();
    }
    text
}

/// Findings of non-finite numbers in a report and its text, as one error.
fn finite_or(findings: Vec<String>) -> Result<Outcome, String> {
    if findings.is_empty() {
        Ok(Outcome::Finite)
    } else {
        Err(format!("non-finite output: {}", findings.join("; ")))
    }
}

/// The expected work of `s`'s run as `scenario::limits` and `erasure scan` count it: stars x
/// (all encounters + pendulum steps), an upper figure for the hybrid sampler.
fn run_work(s: &Scenario) -> f64 {
    let setup = report::run::setup(s).expect("an accepted scenario sets up its run");
    let e = &setup.spec;
    let rate = setup.population.encounter_rate(setup.resonance.radius);
    e.stars as f64
        * (rate * e.duration
            + e.duration / setup.resonance.libration_period() * setup.steps_per_libration as f64)
}

/// Run `case` on `base` (module docs): its outcome, or what went wrong.
fn run_case(base: &Scenario, case: &Case) -> Result<Outcome, String> {
    let mut set: Vec<String> = case.keys.iter().map(|(k, _)| k.clone()).collect();
    set.extend(CHEAP.iter().map(|(k, _)| k.to_string()));
    if case.command == Command::Scan {
        return run_scan(base, case, &set);
    }
    let s = match base.with_overrides(&case.keys) {
        Ok(s) => s,
        Err(e) => return refusal(&e, &set),
    };
    if too_costly(case.command, &s) {
        return Ok(Outcome::Validated);
    }
    match case.command {
        Command::Analytic => match report::analytic(&s) {
            Ok(r) => finite_or(
                [
                    non_finite_paths(&r),
                    non_finite_lines(&erasure::output::table::analytic_text(&r)),
                ]
                .concat(),
            ),
            Err(e) => report_refusal(error_chain(&e), &set),
        },
        Command::Run => {
            if run_work(&s) > MAX_RUN_WORK {
                return Ok(Outcome::Validated);
            }
            let setup = report::run::setup(&s).map_err(|e| error_chain(&e))?;
            match report::run::run_scenario(&setup, Some(1), false, &|| {}) {
                Ok(out) => finite_or(non_finite_debug_fields(&without_empty_samples(
                    &out.summary,
                ))),
                Err(e) => report_refusal(error_chain(&e), &set),
            }
        }
        Command::Flyby => match report::flyby(&s) {
            Ok(r) => finite_or(
                [
                    non_finite_paths(&r),
                    non_finite_lines(&erasure::output::table::flyby_text(&r)),
                ]
                .concat(),
            ),
            Err(e) => report_refusal(error_chain(&e), &set),
        },
        Command::FerrersFit => match report::ferrers_fit(&s, &FitOptions::default()) {
            Ok(r) => finite_or(
                [
                    non_finite_paths(&r),
                    non_finite_lines(&erasure::output::table::ferrers_fit_text(&r)),
                ]
                .concat(),
            ),
            Err(e) => report_refusal(error_chain(&e), &set),
        },
        Command::KickResponse => match report::kick_response::kick_response(&s, &|| {}) {
            Ok(r) => finite_or(
                [
                    non_finite_paths(&r),
                    non_finite_lines(&erasure::output::table::kick_response_text(
                        &r, &s.source, 0.0,
                    )),
                ]
                .concat(),
            ),
            Err(e) => report_refusal(error_chain(&e), &set),
        },
        Command::Scan => unreachable!("handled above"),
    }
}

/// A two-point scan of the case's first key over its two drawn values, the other keys set.
fn run_scan(base: &Scenario, case: &Case, set: &[String]) -> Result<Outcome, String> {
    let (key, first) = case.keys[0].clone();
    let fixed = match base.with_overrides(&case.keys[1..]) {
        Ok(s) => s,
        Err(e) => return refusal(&e, set),
    };
    let second = case
        .scan_second
        .clone()
        .expect("a scan case has a second value");
    let definition = scan::ScanDefinition::new(vec![scan::ScanAxis {
        key: key.clone(),
        values: vec![first, second],
    }])
    .map_err(|e| e.to_string())?;
    let plan = match scan::plan(&fixed, definition) {
        Ok(p) => p,
        Err(scan::ScanError::InvalidPoint { source, .. }) => return refusal(&source, set),
        Err(e) => return report_refusal(error_chain(&e), set),
    };
    if plan
        .points
        .iter()
        .any(|p| run_work(&p.scenario) > MAX_RUN_WORK)
    {
        return Ok(Outcome::Validated);
    }
    match scan::scan(&plan, Some(1), &|_| {}) {
        Ok((result, summaries)) => {
            let mut findings = non_finite_paths(&result);
            findings.extend(non_finite_lines(&erasure::output::scan_table::scan_text(
                &result,
            )));
            for (i, s) in summaries.iter().enumerate() {
                findings.extend(
                    non_finite_debug_fields(&without_empty_samples(s))
                        .into_iter()
                        .map(|f| format!("point {i}: {f}")),
                );
            }
            finite_or(findings)
        }
        Err(e) => report_refusal(error_chain(&e), set),
    }
}

/// `summary` with the statistics of an empty sample set to 0, each only where its sample is
/// empty: the share of escapes by a single kick when no star escaped (0/0), the kurtosis of a
/// mass bin whose kick sums are all zero, and the standard error of Delta I_rms where it is 0.
/// The summary stores these as NaN sentinels (the table prints "no escapes", the JSON null);
/// they are the small-sample statistics' to make `Option`s, not a value's to refuse, so the
/// fuzzer checks every other number and these only where the sample is not empty.
fn without_empty_samples(
    summary: &erasure::montecarlo::summary::RunSummary,
) -> erasure::montecarlo::summary::RunSummary {
    let mut s = summary.clone();
    let none_escaped = s.series.last().is_none_or(|t| t.escaped.value == 0.0);
    if none_escaped && s.single_kick_escape_share.value.is_nan() {
        s.single_kick_escape_share.value = 0.0;
        s.single_kick_escape_share.stderr = 0.0;
    }
    for b in &mut s.bins {
        if b.d_measured.value == 0.0 && b.excess_kurtosis.is_nan() {
            b.excess_kurtosis = 0.0;
            b.excess_kurtosis_stderr = 0.0;
        }
    }
    for t in &mut s.series {
        if t.delta_i_rms.value == 0.0 && t.delta_i_rms.stderr.is_nan() {
            t.delta_i_rms.stderr = 0.0;
        }
    }
    s
}

/// `case` under `catch_unwind`: a panic becomes an error naming the case.
fn checked(base: &Scenario, case: &Case) -> Result<Outcome, String> {
    catch_unwind(AssertUnwindSafe(|| run_case(base, case))).unwrap_or_else(|panic| {
        let message = panic
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        Err(format!("panicked: {message}"))
    })
}

fn env_number(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|v| v.trim().parse().ok())
}

#[test]
fn every_accepted_fuzzed_scenario_gives_finite_output_and_every_refusal_names_its_key() {
    let cases = env_number("ERASURE_FUZZ_CASES").map_or(CI_CASES, |n| n as usize);
    let seed = env_number("ERASURE_FUZZ_SEED").unwrap_or(SEED);
    let base = cheap_base();
    let mut rng = erasure::rng::auxiliary_stream(seed, 0);
    // drawn in order, run in parallel: the cases do not depend on the thread count
    let drawn: Vec<Case> = (0..cases).map(|_| Case::draw(&mut rng)).collect();
    let started = std::time::Instant::now();
    let outcomes: Vec<(Result<Outcome, String>, f64)> = {
        use rayon::prelude::*;
        drawn
            .par_iter()
            .map(|case| {
                let t0 = std::time::Instant::now();
                (checked(&base, case), t0.elapsed().as_secs_f64())
            })
            .collect()
    };
    let (mut refused, mut finite, mut validated) = (0, 0, 0);
    let mut seconds = [0.0f64; COMMANDS.len()];
    let mut failures = Vec::new();
    for (i, (case, (outcome, t))) in drawn.iter().zip(outcomes).enumerate() {
        let which = COMMANDS
            .iter()
            .position(|c| *c == case.command)
            .unwrap_or(0);
        seconds[which] += t;
        match outcome {
            Ok(Outcome::Refused(_)) => refused += 1,
            Ok(Outcome::Finite) => finite += 1,
            Ok(Outcome::Validated) => validated += 1,
            Err(why) => failures.push(format!("case {i}: {}: {why}", case.shown())),
        }
    }
    eprintln!(
        "scenario fuzz, seed {seed}: {cases} cases in {:.1} s (wall): {finite} run with finite output, \
         {refused} refused naming their key, {validated} accepted but too costly to run here, \
         {} failures; CPU seconds by command {:?}",
        started.elapsed().as_secs_f64(),
        failures.len(),
        COMMANDS
            .iter()
            .zip(seconds)
            .map(|(c, t)| format!("{c:?} {t:.1}"))
            .collect::<Vec<_>>()
    );
    // the draws must reach both sides of the validator, or the fuzzer tests nothing
    assert!(
        finite >= cases / 10 && refused >= cases / 10,
        "{finite} finite, {refused} refused"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// What a fixed scenario must give.
#[derive(Debug)]
enum Expect {
    /// Refused, naming this key.
    Refused(&'static str),
    /// Run, every number finite.
    Finite,
}

/// The scenarios that failed before their bound or fix (the reproductions of the bounds in
/// `erasure::scenario::bounds` and `report::kick_response::MIN_RESOLVED_IMPULSE`, and the
/// fuzzer's findings), each with what it must give now. A scan case varies its first key over
/// the first value and `then`.
const REGRESSIONS: &[(Command, &[(&str, &str)], Option<&str>, Expect)] = {
    use Command::*;
    use Expect::*;
    const ALPHA: &str = "subhaloes.einasto_alpha";
    const R_M2: &str = "subhaloes.einasto_r_minus2_over_r200";
    &[
        // the incomplete gamma function panicked
        (Analytic, &[(ALPHA, "4000")], None, Refused(ALPHA)),
        (Analytic, &[(ALPHA, "1e4")], None, Refused(ALPHA)),
        (Analytic, &[(ALPHA, "1e308")], None, Refused(ALPHA)),
        (Analytic, &[(ALPHA, "1e-308")], None, Refused(ALPHA)),
        (Analytic, &[(ALPHA, "1e-310")], None, Refused(ALPHA)),
        (Analytic, &[(ALPHA, "1e-320")], None, Refused(ALPHA)),
        (Run, &[(ALPHA, "4000")], None, Refused(ALPHA)),
        (Scan, &[(ALPHA, "0.678")], Some("4000"), Refused(ALPHA)),
        (Analytic, &[(R_M2, "1e-310")], None, Refused(R_M2)),
        (Analytic, &[(R_M2, "5e-324")], None, Refused(R_M2)),
        (
            Analytic,
            &[(R_M2, "1.7976931348623157e308")],
            None,
            Refused(R_M2),
        ),
        // the edges of the new ranges run
        (Analytic, &[(ALPHA, "0.02")], None, Finite),
        (Analytic, &[(ALPHA, "100")], None, Finite),
        // a top hat out to r_-2 = 0.21 kpc, inside r_res: P(r_res) = 0, refused by limits
        (
            Analytic,
            &[(ALPHA, "100"), (R_M2, "1e-3")],
            None,
            Refused(ALPHA),
        ),
        (Analytic, &[(ALPHA, "100"), (R_M2, "1e3")], None, Finite),
        (Analytic, &[(ALPHA, "0.02"), (R_M2, "1e-3")], None, Finite),
        // NaN fit tables, epsilon 0 and tau_lib inf
        (
            FerrersFit,
            &[("bar.ferrers_semi_major_axis_kpc", "1e-300")],
            None,
            Refused("bar.ferrers_semi_major_axis_kpc"),
        ),
        (
            FerrersFit,
            &[("bar.ferrers_semi_major_axis_kpc", "1e300")],
            None,
            Refused("bar.ferrers_semi_major_axis_kpc"),
        ),
        (
            FerrersFit,
            &[("bar.ferrers_axis_ratio_z", "1e-300")],
            None,
            Refused("bar.ferrers_axis_ratio_z"),
        ),
        (
            FerrersFit,
            &[("bar.ferrers_mass_msun", "1e-320")],
            None,
            Refused("bar.ferrers_mass_msun"),
        ),
        (
            FerrersFit,
            &[("bar.ferrers_mass_msun", "1e300")],
            None,
            Refused("bar.ferrers_mass_msun"),
        ),
        (
            FerrersFit,
            &[("bar.strength", "1e-320")],
            None,
            Refused("bar.strength"),
        ),
        (
            Analytic,
            &[("bar.ferrers_mass_msun", "1e-320")],
            None,
            Refused("bar.ferrers_mass_msun"),
        ),
        (
            FerrersFit,
            &[("bar.ferrers_semi_major_axis_kpc", "1e-3")],
            None,
            Finite,
        ),
        (
            FerrersFit,
            &[("bar.ferrers_semi_major_axis_kpc", "1e3")],
            None,
            Finite,
        ),
        (
            FerrersFit,
            &[("bar.ferrers_mass_msun", "1e5")],
            None,
            Finite,
        ),
        (
            FerrersFit,
            &[("bar.ferrers_mass_msun", "1e13")],
            None,
            Finite,
        ),
        (
            FerrersFit,
            &[("bar.ferrers_axis_ratio_z", "0.01")],
            None,
            Finite,
        ),
        (Analytic, &[("bar.strength", "1e-6")], None, Finite),
        // R = inf, gamma NaN +- -inf
        (
            KickResponse,
            &[("kick_response.mass_min_msun", "1e-300")],
            None,
            Refused("kick_response.mass_min_msun"),
        ),
        (
            KickResponse,
            &[("kick_response.impact_parameter_min_kpc", "1e-300")],
            None,
            Refused("kick_response.impact_parameter_min_kpc"),
        ),
        // |u| = inf
        (
            Flyby,
            &[("flyby.subhalo_speed_km_s", "1e300")],
            None,
            Refused("flyby.subhalo_speed_km_s"),
        ),
        (
            Flyby,
            &[("flyby.subhalo_speed_km_s", "299792")],
            None,
            Finite,
        ),
        // Delta = inf, pred lib NaN; strong NaN per star per Myr; no encounters, NaN kurtosis
        (
            Run,
            &[("bar.strength", "1e-320")],
            None,
            Refused("bar.strength"),
        ),
        (
            Run,
            &[
                ("ensemble.sampler", "\"hybrid\""),
                ("ensemble.weak_kick_limit", "1e-320"),
            ],
            None,
            Refused("ensemble.weak_kick_limit"),
        ),
        (
            Run,
            &[("ensemble.duration_gyr", "1e-320")],
            None,
            Refused("ensemble.duration_gyr"),
        ),
        (
            Scan,
            &[("ensemble.duration_gyr", "0.02")],
            Some("1e-320"),
            Refused("ensemble.duration_gyr"),
        ),
    ]
};

#[test]
fn reproduced_and_fuzzer_found_scenarios_are_refused_naming_the_key_or_finite() {
    let base = cheap_base();
    let value = |text: &str| scenario::parse_assignment(&format!("k={text}")).unwrap().1;
    let mut wrong = Vec::new();
    for (command, keys, then, expect) in REGRESSIONS {
        let case = Case {
            command: *command,
            keys: keys
                .iter()
                .map(|(k, v)| (k.to_string(), value(v)))
                .collect(),
            scan_second: then.map(value),
        };
        let got = checked(&base, &case);
        let ok = match (expect, &got) {
            (Expect::Refused(key), Ok(Outcome::Refused(named))) => named == key,
            (Expect::Finite, Ok(Outcome::Finite)) => true,
            _ => false,
        };
        if !ok {
            wrong.push(format!(
                "{}: expected {expect:?}, got {got:?}",
                case.shown()
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
