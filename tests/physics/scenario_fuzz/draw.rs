//! The fuzzer's draws (`tests/physics/scenario_fuzz.rs`, module docs): the cheap base, the keys and
//! how their values are drawn, the commands and their weights, and one case.

use erasure::scenario::{self, Scenario};
use rand::RngExt;
use toml::Value;

/// The cheap base every case starts from.
pub const CHEAP: &[(&str, &str)] = &[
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
pub enum Kind {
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

pub const fn float(default: f64) -> Kind {
    Kind::Float {
        default,
        lo: None,
        hi: None,
    }
}

pub const fn bounded(default: f64, lo: f64, hi: f64) -> Kind {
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
pub const KEYS: &[(&str, Kind)] = &[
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
    ("ensemble.stars", Kind::Int { lo: 1, hi: 6 }),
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
pub fn too_costly(command: Command, s: &Scenario) -> bool {
    let f = &s.flyby;
    let k = &s.kick_response;
    match command {
        Command::Flyby => f.slow_angles > 1 || f.duration > erasure::units::from_gyr(0.31),
        Command::KickResponse => k.masses * k.impact_parameters * k.speeds * k.samples > 2,
        _ => false,
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    Analytic,
    Run,
    Flyby,
    FerrersFit,
    KickResponse,
    Scan,
}

pub const COMMANDS: [Command; 6] = [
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
pub const COMMAND_WEIGHTS: [u32; 6] = [2, 3, 4, 2, 4, 1];

pub type Rng = erasure::rng::Pcg64;

pub fn pick<'a, T>(rng: &mut Rng, items: &'a [T]) -> &'a T {
    &items[rng.random_range(0..items.len())]
}

pub fn log_uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    (lo.ln() + (hi.ln() - lo.ln()) * rng.random::<f64>()).exp()
}

/// One ulp of `x` towards +inf (`up`) or -inf.
pub fn ulp_step(x: f64, up: bool) -> f64 {
    if up { x.next_up() } else { x.next_down() }
}

pub fn draw_float(rng: &mut Rng, default: f64, lo: Option<f64>, hi: Option<f64>) -> f64 {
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
        // log-uniform inside the accepted range where it has one, else over 600 decades
        3 => match (lo, hi) {
            (Some(lo), Some(hi)) if lo > 0.0 => log_uniform(rng, lo, hi),
            _ => log_uniform(rng, 1e-300, 1e300),
        },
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

pub fn draw_value(rng: &mut Rng, kind: Kind) -> Value {
    match kind {
        Kind::Float { default, lo, hi } => Value::Float(draw_float(rng, default, lo, hi)),
        Kind::Int { lo, hi } => {
            // below lo only lo - 1, 0 and -1; `ensemble.stars` from 1, where the statistics a
            // sample does not define are reasons, not NaN
            let choices = [lo, lo + 1, hi - 1, hi, hi + 1, lo - 1, 0, -1];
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
pub struct Case {
    pub command: Command,
    pub keys: Vec<(String, Value)>,
    /// For a scan: the second value of the first key (the first value is in `keys`).
    pub scan_second: Option<Value>,
}

impl Case {
    pub fn draw(rng: &mut Rng) -> Case {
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

    pub fn shown(&self) -> String {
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
pub fn toml_text(v: &Value) -> String {
    match v {
        Value::Float(x) if x.is_nan() => "nan".into(),
        Value::Float(x) => format!("{x:?}"),
        other => other.to_string(),
    }
}
