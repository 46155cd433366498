//! The checks that run after every key has been validated on its own (issue 8): quantities
//! derived from several keys must be finite and positive, and the work and memory a scenario
//! asks for must be within reach. Each refusal names the key(s) that caused it.
//!
//! - **Derived quantities** (paper `sec:many_subhaloes`, DESIGN.md 2.4-2.5): the resonance
//!   (r_res, epsilon, Delta I_half, tau_lib), P(r_res), N_loc(r_res), <u>, the encounter rate
//!   Gamma = N_loc <u> pi b_max^2, the fixed-centre D_II (eq. `eq:diffusion`) and t_diff. Values
//!   that each pass their own check can still give 0, NaN or infinity together
//!   (`host_r200_kpc = 1e-300`: r_-2^3 underflows and P(r_res) is infinite;
//!   `mass_function_slope = 1e6`: (M/m0)^-alpha_DM overflows). The error names the key(s) the
//!   quantity depends on that differ from the fiducial defaults (the likely culprits), and lists
//!   the others.
//! - **Quadrature cost**: V (before eq. `eq:diffusion`) uses panels of sigma/2 over
//!   [0, v_* + 14 sigma], so 2 v_*/sigma + 28 panels: `velocity_dispersion_km_s = 1e-300`
//!   would ask for 1e302. At most [`MAX_SPEED_PANELS`].
//! - **Speed ratio**: (v_*/sigma)^2 at most [`MAX_SPEED_RATIO_SQUARED`], where the encounter
//!   speed sampler's mixture weights stay within double precision.
//! - **Work** of `erasure run`: the expected number of encounters, stars x Gamma x duration,
//!   plus the pendulum steps, stars x (duration/tau_lib) x steps_per_libration, at most
//!   [`MAX_RUN_WORK`]; of `flyby-grid`/`flyby-map`: at most [`MAX_FLYBY_ORBITS`] perturbed
//!   orbits.
//! - **Memory**: an estimate of what the run (per-star records at every output time) or the
//!   flyby grid holds, at most half the memory of this machine (physical memory, or the cgroup
//!   limit when lower), with both figures in the message. This check depends on the machine.

use super::Scenario;
use super::error::KeyError;
use super::file::RawScenario;
use crate::diffusion::{diffusion_coefficient, diffusion_time};
use crate::units;

/// At most this many Gauss-Legendre panels for the speed integral V (a hundred times the
/// fiducial 2 x 230/200 + 28 = 30 would already be generous; this is 3000 times).
pub const MAX_SPEED_PANELS: f64 = 1e5;

/// At most this (v_*/sigma)^2. The Monte Carlo's encounter speeds are drawn from a mixture
/// whose weights w_k (`montecarlo::encounter::FluxSpeedSampler`) sum to ~exp((v_*/sigma)^2);
/// beyond (v_*/sigma)^2 ~ 709 the sum overflows and its construction never ends (the fuzzer's
/// long run hung there at sigma ~ 8 km/s). 600 keeps the sum below ~1e261.
pub const MAX_SPEED_RATIO_SQUARED: f64 = 600.0;

/// At most this many expected encounters plus pendulum steps in one `erasure run`: about
/// 6 days of one core at the exact sampler's measured 1.9e7 encounters per second (README).
/// The encounters counted are the exact process's; for the hybrid sampler, when that count is
/// over the limit, its strong encounters (0.06 of 1833 per star per Myr in the fiducial run)
/// plus one weak draw per step and mass decade (`check_size`), so that 1e6 fiducial hybrid
/// stars over 8 Gyr (about half an hour on 2 cores) are allowed.
pub const MAX_RUN_WORK: f64 = 1e13;

/// At most this many perturbed orbits in one `flyby-grid` or `flyby-map`: about 3.5 days of
/// one core at 30 ms per 8-Gyr orbit (DESIGN.md 2.6's performance anchor).
pub const MAX_FLYBY_ORBITS: f64 = 1e7;

/// A size in bytes for messages: "812 B", "70.0 kB", "1.20 GB" (powers of 1000).
pub fn human_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    match bytes {
        0..1_000 => format!("{bytes} B"),
        1_000..1_000_000 => format!("{:.1} kB", b / 1e3),
        1_000_000..1_000_000_000 => format!("{:.1} MB", b / 1e6),
        _ => format!("{:.2} GB", b / 1e9),
    }
}

/// The value of dotted `key` in a resolved scenario, as TOML-ish text ("(unset)" if absent).
fn value_of(raw: &serde_json::Value, key: &str) -> serde_json::Value {
    let mut v = raw;
    for part in key.split('.') {
        match v.get(part) {
            Some(next) => v = next,
            None => return serde_json::Value::Null,
        }
    }
    v.clone()
}

fn shown(value: &serde_json::Value) -> String {
    match value {
        serde_json::Value::Null => "(unset)".into(),
        other => other.to_string(),
    }
}

/// The error for a derived `quantity` that came out `value`, depending on `keys`.
fn derived_error(s: &Scenario, quantity: &str, value: f64, keys: &[&str]) -> KeyError {
    let resolved = serde_json::to_value(&s.resolved).unwrap_or_default();
    let defaults = serde_json::to_value(RawScenario::default().with_defaults()).unwrap_or_default();
    let (changed, unchanged): (Vec<&str>, Vec<&str>) = keys
        .iter()
        .partition(|k| value_of(&resolved, k) != value_of(&defaults, k));
    let (named, others) = if changed.is_empty() {
        (unchanged.clone(), Vec::new())
    } else {
        (changed, unchanged)
    };
    let first = named[0];
    let mut allowed = format!(
        "a value for which {quantity} is finite and > 0; with this scenario it is {value:e}"
    );
    if named.len() > 1 {
        let rest: Vec<String> = named[1..]
            .iter()
            .map(|k| format!("{k} = {}", shown(&value_of(&resolved, k))))
            .collect();
        allowed.push_str(&format!(" (set together with {})", rest.join(", ")));
    }
    if !others.is_empty() {
        allowed.push_str(&format!(
            "; it also depends on {} (at their defaults)",
            others.join(", ")
        ));
    }
    KeyError::new(first, shown(&value_of(&resolved, first)), allowed)
}

fn good(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

const GALAXY_BAR: [&str; 7] = [
    "galaxy.circular_velocity_km_s",
    "galaxy.core_radius_kpc",
    "bar.pattern_speed_km_s_kpc",
    "bar.strength",
    "bar.scale_length_kpc",
    "resonance.n_r",
    "resonance.n_phi",
];
const RADIAL: [&str; 4] = [
    "subhaloes.einasto_alpha",
    "subhaloes.einasto_r_minus2_over_r200",
    "subhaloes.host_r200_kpc",
    "subhaloes.radial_normalisation",
];
const MASS_FUNCTION: [&str; 8] = [
    "subhaloes.mass_min_msun",
    "subhaloes.mass_max_msun",
    "subhaloes.mass_function_amplitude_per_msun",
    "subhaloes.mass_function_pivot_msun",
    "subhaloes.mass_function_slope",
    "subhaloes.wdm_mass_kev",
    "subhaloes.wdm_suppression_exponent",
    "subhaloes.density_scale",
];
const VELOCITIES: [&str; 2] = [
    "subhaloes.velocity_dispersion_km_s",
    "subhaloes.star_speed_km_s",
];
const PROFILE: [&str; 4] = [
    "subhaloes.profile",
    "subhaloes.scale_radius_at_1e8_kpc",
    "subhaloes.scale_radius_factor",
    "subhaloes.max_impact_parameter_kpc",
];

/// Every derived quantity finite and > 0 (module docs).
pub fn check_derived(s: &Scenario) -> Result<(), KeyError> {
    let res = s
        .resonance()
        .map_err(|e| KeyError::new("resonance.n_r", s.resonance.n_r, e.to_string()))?;
    for (name, v) in [
        ("r_res", res.radius),
        ("epsilon = |Phi_b(r_res)|", res.epsilon),
        ("Delta I_half", res.half_width()),
        ("tau_lib", res.libration_period()),
    ] {
        if !good(v) {
            let keys: Vec<&str> = GALAXY_BAR.iter().chain(&["bar.model"]).copied().collect();
            return Err(derived_error(s, name, v, &keys));
        }
    }
    let r = res.radius;
    let pop = s.population();
    let with = |a: &[&'static str], b: &[&'static str]| -> Vec<&'static str> {
        a.iter().chain(b).copied().collect()
    };
    let p = pop.radial.density(r);
    if !good(p) {
        return Err(derived_error(
            s,
            "P(r_res) (the subhalo density profile at r_res)",
            p,
            &with(&RADIAL, &GALAXY_BAR),
        ));
    }
    let n_loc = pop.local_number_density(r);
    if !good(n_loc) {
        return Err(derived_error(
            s,
            "N_loc(r_res) (the local number density of subhaloes)",
            n_loc,
            &[&MASS_FUNCTION[..], &RADIAL, &GALAXY_BAR].concat(),
        ));
    }
    let u = pop.velocities.mean_speed();
    if !good(u) {
        return Err(derived_error(
            s,
            "<u> (the mean relative speed)",
            u,
            &VELOCITIES,
        ));
    }
    let v = &pop.velocities;
    let panels = 2.0 * v.star_speed / v.sigma + 28.0;
    if panels.is_nan() || panels > MAX_SPEED_PANELS {
        return Err(KeyError::new(
            "subhaloes.velocity_dispersion_km_s",
            v.sigma,
            format!(
                "at least v_*/{:.0} = {:.3e} km/s with subhaloes.star_speed_km_s = {}: the speed integral \
                 V takes 2 v_*/sigma + 28 panels, at most {MAX_SPEED_PANELS:e}",
                (MAX_SPEED_PANELS - 28.0) / 2.0,
                2.0 * v.star_speed / (MAX_SPEED_PANELS - 28.0),
                v.star_speed
            ),
        ));
    }
    let a2 = (v.star_speed / v.sigma).powi(2);
    if a2.is_nan() || a2 > MAX_SPEED_RATIO_SQUARED {
        return Err(KeyError::new(
            "subhaloes.velocity_dispersion_km_s",
            v.sigma,
            format!(
                "at least v_*/{:.1} = {:.4} km/s with subhaloes.star_speed_km_s = {} (numerical: the \
                 encounter speeds' mixture weights sum to ~exp((v_*/sigma)^2), which leaves \
                 double precision beyond (v_*/sigma)^2 = 709; physical: a host's subhaloes \
                 move at ~100-300 km/s)",
                MAX_SPEED_RATIO_SQUARED.sqrt(),
                v.star_speed / MAX_SPEED_RATIO_SQUARED.sqrt(),
                v.star_speed
            ),
        ));
    }
    let rate = pop.encounter_rate(r);
    if !good(rate) {
        return Err(derived_error(
            s,
            "the encounter rate (N_loc <u> pi b_max^2)",
            rate,
            &[
                with(&MASS_FUNCTION, &RADIAL),
                with(&VELOCITIES, &["subhaloes.max_impact_parameter_kpc"]),
            ]
            .concat(),
        ));
    }
    let d = diffusion_coefficient(&res, &pop, pop.mass_function.mass_max);
    let all: Vec<&str> = [&MASS_FUNCTION[..], &RADIAL, &VELOCITIES, &PROFILE].concat();
    if !good(d) {
        return Err(derived_error(
            s,
            "D_II (eq. diffusion, fixed centre)",
            d,
            &all,
        ));
    }
    let t = diffusion_time(res.half_width(), d);
    if !good(t) {
        let keys: Vec<&str> = [&all[..], &GALAXY_BAR].concat();
        return Err(derived_error(s, "t_diff", t, &keys));
    }
    Ok(())
}

/// Memory this process may use, bytes: physical memory, or the cgroup v2 limit when lower.
pub fn machine_memory() -> Option<u64> {
    // SAFETY: sysconf only reads system configuration.
    let (pages, page) = unsafe {
        (
            libc::sysconf(libc::_SC_PHYS_PAGES),
            libc::sysconf(libc::_SC_PAGESIZE),
        )
    };
    let physical = (pages > 0 && page > 0).then(|| pages as u64 * page as u64)?;
    let cgroup = std::fs::read_to_string("/sys/fs/cgroup/memory.max")
        .ok()
        .and_then(|t| t.trim().parse::<u64>().ok());
    Some(cgroup.map_or(physical, |c| c.min(physical)))
}

fn memory_check(key: &str, value: String, what: &str, bytes: f64) -> Result<(), KeyError> {
    let Some(memory) = machine_memory() else {
        return Ok(());
    };
    if bytes > memory as f64 / 2.0 {
        return Err(KeyError::new(
            key,
            value,
            format!(
                "a value whose {what} fits in half this machine's memory ({} of {}); this one \
                 needs about {}",
                human_bytes(memory / 2),
                human_bytes(memory),
                if bytes < u64::MAX as f64 {
                    human_bytes(bytes as u64)
                } else {
                    format!("{bytes:.1e} bytes")
                }
            ),
        ));
    }
    Ok(())
}

/// Work and memory of `erasure run` and the flyby grids (module docs).
pub fn check_size(s: &Scenario) -> Result<(), KeyError> {
    let e = &s.ensemble;
    let stars = e.stars as f64;
    let res = s
        .resonance()
        .map_err(|err| KeyError::new("resonance.n_r", s.resonance.n_r, err.to_string()))?;
    let pop = s.population();
    let mut encounters = pop.encounter_rate(res.radius) * e.duration;
    let mut steps = e.duration / res.libration_period() * e.steps_per_libration as f64;
    let mut work = stars * (encounters + steps);
    let mut counted = "encounters";
    // The exact process's count overstates the hybrid's work, which draws only the strong
    // encounters and, per pendulum step, one Gaussian per mass decade. Building the hybrid
    // costs a fraction of a second, so it is built only for a run the exact count refuses.
    if let (crate::montecarlo::hybrid::SamplerChoice::Hybrid { weak_kick_limit }, true) =
        (e.sampler, work.is_finite() && work > MAX_RUN_WORK)
    {
        use crate::montecarlo::encounter::EncounterSampler;
        let step = res.libration_period() / e.steps_per_libration as f64;
        // the calibrated response changes the split (`montecarlo::hybrid`, "Calibrated
        // response"), so the count is that of the split the run builds
        let table = match s.subhaloes.response {
            super::ResponseModel::Impulse => None,
            super::ResponseModel::Calibrated => Some(
                crate::diffusion::calibrated::ResponseTable::shipped().map_err(|err| {
                    KeyError::new("subhaloes.response", "\"calibrated\"", err.to_string())
                })?,
            ),
        };
        let hybrid = crate::montecarlo::hybrid::HybridSampler::with_response(
            &res,
            &pop,
            s.subhaloes.kick,
            weak_kick_limit,
            step,
            table.as_ref(),
        );
        let decades = hybrid.mass_bin_edges().len().saturating_sub(1) as f64;
        encounters = hybrid.rate() * e.duration;
        steps *= 1.0 + decades;
        work = stars * (encounters + steps);
        counted = "strong encounters";
    }
    if work.is_nan() || work > MAX_RUN_WORK {
        // Name steps_per_libration only when it was raised and the run at the default would pass.
        let default = super::ensemble::DEFAULT_STEPS_PER_LIBRATION;
        let at_default = steps * default as f64 / e.steps_per_libration as f64;
        let (key, value) = if e.steps_per_libration > default
            && stars * (encounters + at_default) <= MAX_RUN_WORK
        {
            (
                "ensemble.steps_per_libration",
                e.steps_per_libration.to_string(),
            )
        } else {
            ("ensemble.stars", e.stars.to_string())
        };
        return Err(KeyError::new(
            key,
            value,
            format!(
                "a run of at most {MAX_RUN_WORK:e} encounters plus pendulum steps (about 6 days \
                 of one core); this one expects {work:.2e}: {} stars x ({encounters:.2e} \
                 {counted} + {steps:.2e} steps) per star over duration_gyr = {} (encounter \
                 rate {:.3e} per star per Myr, tau_lib = {:.3} Gyr)",
                e.stars,
                units::to_gyr(e.duration),
                units::per_time_unit_to_per_myr(pop.encounter_rate(res.radius)),
                units::to_gyr(res.libration_period()),
            ),
        ));
    }
    // Per star and output time: a Snapshot (24 bytes) and the per-decade kick sums (a Vec
    // header, 24 bytes, and 8 bytes per decade); plus ~256 bytes of state per star.
    let times = (e.duration / e.output_interval).ceil();
    let decades = (pop.mass_function.mass_max / pop.mass_function.mass_min)
        .log10()
        .ceil()
        + 1.0;
    let bytes = stars * (256.0 + times * (48.0 + 8.0 * decades));
    memory_check(
        "ensemble.stars",
        e.stars.to_string(),
        &format!(
            "per-star records ({} stars x {times} output times)",
            e.stars
        ),
        bytes,
    )?;
    let f = &s.flyby;
    let g = &f.grid;
    let grid_points = (g.masses * g.impact_parameters * g.speeds) as f64;
    let grid_orbits = grid_points * g.slow_angles as f64;
    let map_orbits = (f.map.masses * f.map.scale_radii) as f64 * g.slow_angles as f64;
    for (key, orbits, what) in [
        (
            "flyby.grid_masses",
            grid_orbits,
            "grid_masses x grid_impact_parameters x grid_speeds x grid_slow_angles",
        ),
        (
            "flyby.map_masses",
            map_orbits,
            "map_masses x map_scale_radii x grid_slow_angles",
        ),
    ] {
        if orbits.is_nan() || orbits > MAX_FLYBY_ORBITS {
            return Err(KeyError::new(
                key,
                if key == "flyby.grid_masses" {
                    g.masses
                } else {
                    f.map.masses
                },
                format!(
                    "at most {MAX_FLYBY_ORBITS:e} perturbed orbits ({what}; about 3.5 days of one \
                     core at 30 ms an orbit); this one asks for {orbits:.3e}"
                ),
            ));
        }
    }
    // Per grid point: ~112 bytes and one f64 per delay.
    memory_check(
        "flyby.grid_masses",
        g.masses.to_string(),
        "flyby grid",
        grid_points * (112.0 + 8.0 * f.delays.len() as f64),
    )
}
