//! Scenario fuzzer: every value the scenario validator accepts gives finite numbers in every
//! output of every command, and every value it refuses is refused naming a key that was set.
//!
//! # What it draws (`scenario_fuzz/draw.rs`)
//! A seeded generator (`rand_pcg::Pcg64`, seed [`SEED`]; the cases are drawn in order, then run
//! in parallel) draws each case as one command and one to four keys of `draw::KEYS` (every
//! `[galaxy]`, `[bar]`, `[resonance]`, `[subhaloes]` and `[ensemble]` key, the single flyby's
//! and the kick-response grid's; one key in 4 cases of 10, two in 3, three in 2, four in 1),
//! set at once on top of a cheap base (`draw::CHEAP`: 4 stars over 20 Myr with the exact
//! sampler, a 0.3-Gyr flyby with one slow angle, a 1 x 1 x 1 kick-response grid of 2 flybys).
//! A float key's value is, out of 10 draws:
//! - 2: an edge of its accepted range (the library's own bound constants,
//!   `erasure::scenario::bounds` and `MASS_RANGE`: the bound, one ulp inside and one outside),
//!   or the smallest normal or subnormal double;
//! - 1: a subnormal (5e-324, 1e-320, 1e-310), the smallest normal double or 1e-300;
//! - 1: a huge value (1e300, 1e308, `f64::MAX`, just below the upper bound);
//! - 1: log-uniform over the accepted range (over [1e-300, 1e300] for a key bounded only by
//!   its sign);
//! - 4: within 10^-3..10^3 of the key's default;
//! - 1: zero, a negative value, NaN or an infinity, which must be refused.
//!
//! An integer key's value is 0, 1, 2, -1 or a value at or next to its bounds; a text key's one
//! of its choices, or (1 in 8) a word it does not know. The command is `analytic`, a small `run`,
//! `flyby`, `ferrers-fit`, `kick-response` or a two-point `scan` varying the first drawn key,
//! weighted 2:3:4:2:4:1 against their cost, each through the library function the command
//! calls (`erasure::report`).
//!
//! # What it asserts
//! Per case, inside `catch_unwind` (a panic is reported with the case as `--set` flags):
//! - a refusal names a key that the case set: the scenario error's key, or a `section.key` in
//!   what it says is allowed (a bound on several keys names the others there); for an error of
//!   a report after validation, its text;
//! - an accepted scenario's report has no NaN or infinity anywhere: the report is walked by a
//!   checking `serde::Serializer` (`finite`), which records the path of every
//!   non-finite float (checking the JSON would not do: serde_json writes NaN as null); the run
//!   summary, which is not `Serialize`, by its `{:#?}` dump (a statistic the sample does not
//!   define is a reason there, never a NaN); and the text table each command prints
//!   (`erasure::output::table`, `run_table`, `scan_table`), for the words NaN and inf.
//!
//! A run or scan point of more than [`MAX_RUN_WORK`] expected encounters plus steps, or a flyby
//! or kick-response grid larger than the cheap base's, is validated but not run, and counted.
//!
//! # How many cases
//! In CI: [`CI_CASES`] cases at the fixed seed, 11-13 s of wall time on this project's two
//! cores. The long run is the same test with more cases and another seed
//! (`validation/README.md`):
//! `ERASURE_FUZZ_CASES=5000 ERASURE_FUZZ_SEED=7 cargo test --locked --test physics scenario_fuzz -- --nocapture`.
//! Its history at seed 7: 3000 cases hung (the encounter speed sampler at (v_*/sigma)^2 > 709,
//! now refused); 2000 cases (226 s of wall time) found 20 failures: speed offsets up to 1e308
//! km/s (now bounded by c), refusals citing the star speed without its section (now named), a
//! 1-star run's NaN statistics (now reasons) and a cumulative t_diff of inf for a
//! mass-function amplitude of 2.2e-308 (now refused: t_diff is checked on the cumulative
//! table's first row); 1500 cases then found a speed bound naming sigma, at its default, when
//! v0 had been set (now the key that was set). On the current code 2000 cases at seed 7 take
//! 114 s of wall time and find nothing (798 finite, 1176 refused naming their key, 26 too
//! costly to run here), and 2000 at seed 11 neither (95 s).
//!
//! Every failure the fuzzer found became a case of
//! `reproduced_and_fuzzer_found_scenarios_are_refused_naming_the_key_or_finite`
//! (`scenario_fuzz/regressions.rs`), with what must happen: refused naming a given key, or
//! finite output.

use crate::finite::{non_finite_debug_fields, non_finite_lines, non_finite_paths};
use erasure::report::{self, ferrers_fit::FitOptions, scan};
use erasure::scenario::{self, Scenario, ScenarioError};
use std::panic::{AssertUnwindSafe, catch_unwind};
use toml::Value;

#[path = "scenario_fuzz/draw.rs"]
mod draw;
#[path = "scenario_fuzz/regressions.rs"]
mod regressions;

use draw::{CHEAP, COMMANDS, Case, Command, too_costly};
use regressions::{Expect, REGRESSIONS};

/// The CI run's seed.
const SEED: u64 = 20_261_225;

/// Cases in CI (a few seconds; `ERASURE_FUZZ_CASES` raises it).
const CI_CASES: usize = 120;

/// At most this many expected encounters plus pendulum steps in a fuzzed run (or per scan
/// point): ~15 ms at the exact sampler's 1.9e7 encounters per second, beside the ~0.2 s the
/// run's predictions take to set up whatever its length.
const MAX_RUN_WORK: f64 = 3e5;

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
                Ok(out) => finite_or(
                    [
                        non_finite_debug_fields(&out.summary),
                        non_finite_lines(&erasure::output::run_table::run_text(
                            &out.summary,
                            &s,
                            1,
                        )),
                    ]
                    .concat(),
                ),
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
        Command::KickResponse => {
            match report::kick_response::kick_response_report(&s, &|| {}, &|_| {}) {
                Ok(r) => finite_or(
                    [
                        non_finite_paths(&r),
                        non_finite_lines(
                            &erasure::output::kick_response_table::kick_response_text(
                                &r, &s.source, 0.0,
                            ),
                        ),
                    ]
                    .concat(),
                ),
                Err(e) => report_refusal(error_chain(&e), &set),
            }
        }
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
                    non_finite_debug_fields(s)
                        .into_iter()
                        .map(|f| format!("point {i}: {f}")),
                );
            }
            finite_or(findings)
        }
        Err(e) => report_refusal(error_chain(&e), set),
    }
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
         {} failures; seconds in cases by command (cases overlap on the threads) {:?}",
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

/// A report-like value with non-finite floats at known places.
#[derive(serde::Serialize, Debug)]
struct Probe {
    fine: f64,
    list: Vec<f64>,
    nested: Option<Inner>,
    map: std::collections::BTreeMap<String, f32>,
}

#[derive(serde::Serialize, Debug)]
struct Inner {
    value: f64,
}

#[test]
fn the_finite_checks_find_every_non_finite_float_and_its_place() {
    let mut map = std::collections::BTreeMap::new();
    map.insert("a".to_string(), 1.0f32);
    map.insert("b".to_string(), f32::NEG_INFINITY);
    let probe = Probe {
        fine: 1.0,
        list: vec![0.0, f64::NAN, 2.0],
        nested: Some(Inner {
            value: f64::INFINITY,
        }),
        map,
    };
    assert_eq!(
        non_finite_paths(&probe),
        ["list[1] = NaN", "nested.value = inf", "map[\"b\"] = -inf"]
    );
    let clean = Probe {
        fine: 1.0,
        list: vec![1e-320, f64::MAX],
        nested: None,
        map: Default::default(),
    };
    assert!(non_finite_paths(&clean).is_empty());
    assert_eq!(
        non_finite_debug_fields(&probe),
        ["list = NaN", "nested.value = inf", "map.\"b\" = -inf"]
    );
    assert!(non_finite_debug_fields(&clean).is_empty());
    let table = "  D = 1.5e-3 kpc\n  t_diff = inf Gyr\n  R = NaN +- 2\n  information 3\n";
    assert_eq!(
        non_finite_lines(table),
        ["  t_diff = inf Gyr", "  R = NaN +- 2"]
    );
}
