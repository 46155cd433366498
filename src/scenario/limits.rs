//! The checks that run after every key has been validated on its own: quantities
//! derived from several keys must be finite and positive, and the work and memory a scenario
//! asks for must be within reach. Each refusal names the key(s) that caused it.
//!
//! - **Derived quantities** (paper `sec:many_subhaloes`, docs/design.md 2.4-2.5): the resonance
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
//!   flyby grid holds, at most half the memory this process may use (the least of physical
//!   memory, the cgroup v2 and v1 limits, and RLIMIT_AS and RLIMIT_DATA less what the process
//!   already maps: [`machine_memory`]), with both figures and the limit that binds in the
//!   message. This check depends on the machine.

use super::Scenario;
use super::error::KeyError;
use super::file::RawScenario;
use crate::diffusion::{diffusion_coefficient, diffusion_time};
use crate::units;

/// At most this many Gauss-Legendre panels for the speed integral V (a hundred times the
/// fiducial 2 x 230/200 + 28 = 30 would already be generous; this is 3000 times).
pub const MAX_SPEED_PANELS: f64 = 1e5;

/// At most this (v_*/sigma)^2. The Monte Carlo's encounter speeds are drawn from a mixture
/// whose weights w_k (`subhalo::samplers::FluxSpeedSampler`) sum to ~exp((v_*/sigma)^2);
/// beyond (v_*/sigma)^2 ~ 709 the sum overflows and its construction never ends (the fuzzer's
/// long run hung there at sigma ~ 8 km/s). 600 keeps the sum below ~1e261.
pub const MAX_SPEED_RATIO_SQUARED: f64 = 600.0;

/// At most this many expected encounters plus pendulum steps in one `erasure run`: about
/// 6 days of one core at the exact sampler's measured 1.9e7 encounters per second (docs/findings.md).
/// The encounters counted are the exact process's; for the hybrid sampler, when that count is
/// over the limit, its strong encounters (0.06 of 1833 per star per Myr in the fiducial run)
/// plus one weak draw per step and mass decade (`check_size`), so that 1e6 fiducial hybrid
/// stars over 8 Gyr (about half an hour on 2 cores) are allowed.
pub const MAX_RUN_WORK: f64 = 1e13;

/// At most this many perturbed orbits in one `flyby-grid` or `flyby-map`: about 3.5 days of
/// one core at 30 ms per 8-Gyr orbit (docs/design.md 2.6's performance anchor).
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

/// Of the keys a speed bound depends on, the one to name: sigma if it was changed, else the first
/// galaxy, bar or resonance key changed (v_* = v_c(r_res) follows them), else v_* itself; with
/// its resolved value.
fn speed_culprit(s: &Scenario) -> (&'static str, String) {
    let resolved = serde_json::to_value(&s.resolved).unwrap_or_default();
    let defaults = serde_json::to_value(RawScenario::default().with_defaults()).unwrap_or_default();
    let changed = |k: &str| value_of(&resolved, k) != value_of(&defaults, k);
    let key = std::iter::once("subhaloes.velocity_dispersion_km_s")
        .chain(GALAXY_BAR)
        .find(|k| changed(k))
        .unwrap_or("subhaloes.star_speed_km_s");
    (key, shown(&value_of(&resolved, key)))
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
        let (key, value) = speed_culprit(s);
        return Err(KeyError::new(
            key,
            value,
            format!(
                "a subhaloes.velocity_dispersion_km_s (now {}) of at least v_*/{:.0} = {:.3e} km/s \
                 with subhaloes.star_speed_km_s = {}: the speed integral V takes \
                 2 v_*/sigma + 28 panels, at most {MAX_SPEED_PANELS:e}",
                v.sigma,
                (MAX_SPEED_PANELS - 28.0) / 2.0,
                2.0 * v.star_speed / (MAX_SPEED_PANELS - 28.0),
                v.star_speed
            ),
        ));
    }
    let a2 = (v.star_speed / v.sigma).powi(2);
    if a2.is_nan() || a2 > MAX_SPEED_RATIO_SQUARED {
        let (key, value) = speed_culprit(s);
        return Err(KeyError::new(
            key,
            value,
            format!(
                "a subhaloes.velocity_dispersion_km_s (now {}) of at least v_*/{:.1} = {:.4} km/s \
                 with subhaloes.star_speed_km_s = {} (numerical: the \
                 encounter speeds' mixture weights sum to ~exp((v_*/sigma)^2), which leaves \
                 double precision beyond (v_*/sigma)^2 = 709; physical: a host's subhaloes \
                 move at ~100-300 km/s)",
                v.sigma,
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
    let keys: Vec<&str> = [&all[..], &GALAXY_BAR].concat();
    if !good(t) {
        return Err(derived_error(s, "t_diff", t, &keys));
    }
    // The cumulative tables (t_diff(<M), Delta(<M), ...) start a half decade or more above
    // mass_min, and D_II(<M) grows with M: if t_diff is finite at a half decade above mass_min,
    // it is finite on every row. (A tiny mass-function amplitude, 2.2e-308, left D_II(<M_max)
    // and t_diff finite but t_diff(<1e6 M_sun) infinite.)
    let m_low = (pop.mass_function.mass_min * 10f64.sqrt()).min(pop.mass_function.mass_max);
    let t_low = diffusion_time(res.half_width(), diffusion_coefficient(&res, &pop, m_low));
    if !good(t_low) {
        return Err(derived_error(
            s,
            "t_diff(<M) at M a half decade above mass_min (the first row of the cumulative tables)",
            t_low,
            &keys,
        ));
    }
    Ok(())
}

/// A bound on the memory this process may use: bytes, and what sets it (for messages).
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryLimit {
    pub bytes: u64,
    /// "physical memory", "the cgroup v2 limit (memory.max)", "RLIMIT_AS (ulimit -v) of
    /// 122.9 MB less the 31.2 MB this process already maps", ...
    pub source: String,
}

/// A number of bytes in the first line of `path` ("max", a missing file or a value past
/// 2^62, cgroup v1's "unlimited", give None).
fn bytes_in(path: &str) -> Option<u64> {
    let value: u64 = std::fs::read_to_string(path).ok()?.trim().parse().ok()?;
    (value < 1 << 62).then_some(value)
}

/// This process's cgroup directories under /sys/fs/cgroup: (v2 unified path, v1 memory
/// controller path), from /proc/self/cgroup ("0::/PATH" and "N:memory:/PATH"); the root of
/// each as well, which is what a container sees of its own cgroup.
fn cgroup_dirs() -> (Vec<String>, Vec<String>) {
    let text = std::fs::read_to_string("/proc/self/cgroup").unwrap_or_default();
    let mut v2 = vec!["/sys/fs/cgroup".to_string()];
    let mut v1 = vec!["/sys/fs/cgroup/memory".to_string()];
    for line in text.lines() {
        let mut fields = line.splitn(3, ':');
        let (_, controllers, path) = (fields.next(), fields.next(), fields.next());
        let (Some(controllers), Some(path)) = (controllers, path) else {
            continue;
        };
        if path == "/" {
            continue;
        }
        if controllers.is_empty() {
            v2.push(format!("/sys/fs/cgroup{path}"));
        } else if controllers.split(',').any(|c| c == "memory") {
            v1.push(format!("/sys/fs/cgroup/memory{path}"));
        }
    }
    (v2, v1)
}

/// A field of /proc/self/status in kB ("VmSize:  31240 kB"), bytes.
fn own_status_bytes(field: &str) -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with(field))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

/// The soft limit `resource` (a libc RLIMIT_*), bytes; None if unlimited (or unknown).
pub fn soft_rlimit(resource: libc::__rlimit_resource_t) -> Option<u64> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes into a valid rlimit.
    if unsafe { libc::getrlimit(resource, &mut limit) } != 0
        || limit.rlim_cur == libc::RLIM_INFINITY
    {
        return None;
    }
    Some(limit.rlim_cur)
}

/// Every bound on this process's memory: physical memory, the cgroup v2 (memory.max) and v1
/// (memory.limit_in_bytes) limits, and RLIMIT_AS (`ulimit -v`) and RLIMIT_DATA less what the
/// process already maps (VmSize) or holds as data (VmData), since those limits count the
/// whole address space, not what is still to come. With `in_use`, a cgroup limit is less its
/// current usage (memory.current, memory.usage_in_bytes), for what is still available.
fn memory_bounds(in_use: bool) -> Vec<MemoryLimit> {
    let mut bounds = Vec::new();
    // SAFETY: sysconf only reads system configuration.
    let (pages, page) = unsafe {
        (
            libc::sysconf(libc::_SC_PHYS_PAGES),
            libc::sysconf(libc::_SC_PAGESIZE),
        )
    };
    if pages > 0 && page > 0 {
        bounds.push(MemoryLimit {
            bytes: pages as u64 * page as u64,
            source: "physical memory".into(),
        });
    }
    let (v2, v1) = cgroup_dirs();
    for (dirs, limit, usage, name) in [
        (&v2, "memory.max", "memory.current", "the cgroup v2 limit"),
        (
            &v1,
            "memory.limit_in_bytes",
            "memory.usage_in_bytes",
            "the cgroup v1 limit",
        ),
    ] {
        for dir in dirs {
            let Some(max) = bytes_in(&format!("{dir}/{limit}")) else {
                continue;
            };
            let used = if in_use {
                bytes_in(&format!("{dir}/{usage}")).unwrap_or(0)
            } else {
                0
            };
            bounds.push(MemoryLimit {
                bytes: max.saturating_sub(used),
                source: if in_use {
                    format!(
                        "{name} ({dir}/{limit}: {}) less the {} in use",
                        human_bytes(max),
                        human_bytes(used)
                    )
                } else {
                    format!("{name} ({dir}/{limit})")
                },
            });
        }
    }
    for (resource, name, field, what) in [
        (libc::RLIMIT_AS, "RLIMIT_AS (ulimit -v)", "VmSize:", "maps"),
        (
            libc::RLIMIT_DATA,
            "RLIMIT_DATA (ulimit -d)",
            "VmData:",
            "holds as data",
        ),
    ] {
        if let Some(limit) = soft_rlimit(resource) {
            let used = own_status_bytes(field).unwrap_or(0);
            bounds.push(MemoryLimit {
                bytes: limit.saturating_sub(used),
                source: format!(
                    "{name} of {} less the {} this process already {what}",
                    human_bytes(limit),
                    human_bytes(used)
                ),
            });
        }
    }
    bounds
}

/// The memory this process may use at most, bytes, and the limit that binds (the least of
/// [`memory_bounds`]); None if nothing is known.
pub fn machine_memory() -> Option<MemoryLimit> {
    memory_bounds(false).into_iter().min_by_key(|b| b.bytes)
}

/// The memory still available to this process now: the least of MemAvailable
/// (/proc/meminfo: free and reclaimable memory), the cgroup limits less their usage and the
/// address-space and data limits less what the process maps; None if nothing is known.
pub fn available_memory() -> Option<MemoryLimit> {
    let meminfo = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
            Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
        });
    let mut bounds: Vec<MemoryLimit> = memory_bounds(true)
        .into_iter()
        .filter(|b| b.source != "physical memory")
        .collect();
    if let Some(bytes) = meminfo {
        bounds.push(MemoryLimit {
            bytes,
            source: "the machine's available memory (MemAvailable)".into(),
        });
    }
    bounds.into_iter().min_by_key(|b| b.bytes)
}

fn memory_check(key: &str, value: String, what: &str, bytes: f64) -> Result<(), KeyError> {
    let Some(memory) = machine_memory() else {
        return Ok(());
    };
    if bytes > memory.bytes as f64 / 2.0 {
        return Err(KeyError::new(
            key,
            value,
            format!(
                "a value whose {what} fits in half the memory this process may use ({} of {}, \
                 set by {}); this one needs about {}",
                human_bytes(memory.bytes / 2),
                human_bytes(memory.bytes),
                memory.source,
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
            // loading chose it (`response_table::choose`) before this bound
            super::ResponseModel::Calibrated => s.response_table.as_ref().map(|t| &t.table),
        };
        let hybrid = crate::montecarlo::hybrid::HybridSampler::with_response(
            &res,
            &pop,
            s.subhaloes.kick,
            weak_kick_limit,
            step,
            table,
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
