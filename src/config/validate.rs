//! Validation: schema errors from the TOML parser turned into located messages, and the
//! physical checks (sizes, packing, time step, blade clearance).

use super::derived::{Derived, STEPS_PER_CONTACT_MIN};
use super::error::{line_col, ConfigError, ErrorKind};
use super::locate;
use super::schema::{Damping, Frame, Orientation};
use super::{LoadedWorkflow, Point};
use std::path::Path;

/// Known series names of `[analysis] series`.
pub const SERIES: &[&str] = &["omega", "omega_i", "blade", "omega_ring"];
/// Known model names of `[fit] models`.
pub const MODELS: &[&str] = &["ou", "two-ou", "tracer3", "itinerant", "baldovin"];

/// Turn a TOML/serde error into a located [`ConfigError`], naming the nearest valid key for an
/// unknown one.
pub fn from_toml_error(path: &Path, src: &str, e: &toml::de::Error) -> ConfigError {
    let msg = e.message().trim().to_string();
    let (line, column) = e.span().map(|s| line_col(src, s.start)).unwrap_or((0, 0));
    let field = e
        .span()
        .and_then(|s| locate::path_at(src, s.start))
        .unwrap_or_default();
    let (kind, message) = if let Some(rest) = msg.strip_prefix("unknown field ") {
        let names: Vec<&str> = rest.split('`').skip(1).step_by(2).collect();
        let unknown = names.first().copied().unwrap_or("");
        let valid = &names[1.min(names.len())..];
        let nearest = valid
            .iter()
            .map(|v| (strsim::jaro_winkler(unknown, v), *v))
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, v)| v);
        let hint = match nearest {
            Some(n) => format!("; did you mean `{n}`?"),
            None => String::new(),
        };
        (
            ErrorKind::UnknownKey,
            format!(
                "unknown key `{unknown}`{hint} (valid keys here: {})",
                valid.join(", ")
            ),
        )
    } else if e.span().is_some()
        && (msg.starts_with("invalid type")
            || msg.starts_with("unknown variant")
            || msg.contains("did not match any variant")
            || msg.starts_with("invalid value"))
    {
        (ErrorKind::Type, msg)
    } else {
        (ErrorKind::Syntax, msg)
    };
    ConfigError {
        file: path.to_path_buf(),
        line,
        column,
        field,
        kind,
        message,
    }
}

fn check(
    w: &LoadedWorkflow,
    ok: bool,
    field: &str,
    message: impl FnOnce() -> String,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(w.error_at(field, ErrorKind::Physics, message()))
    }
}

fn positive(w: &LoadedWorkflow, v: f64, field: &str, what: &str) -> Result<(), ConfigError> {
    check(w, v.is_finite() && v > 0.0, field, || {
        format!("{what} must be positive and finite, got {v}")
    })
}

/// Checks that do not depend on the sweep point.
pub fn workflow(w: &LoadedWorkflow) -> Result<(), ConfigError> {
    let wf = &w.workflow;
    let name = &wf.workflow.name;
    check(
        w,
        !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_'),
        "workflow.name",
        || format!("the name `{name}` may hold only letters, digits, `-` and `_`"),
    )?;
    let g = &wf.system.grains;
    positive(
        w,
        g.diameter,
        "system.grains.diameter",
        "the grain diameter",
    )?;
    positive(w, g.density, "system.grains.density", "the grain density")?;
    positive(
        w,
        g.young_modulus,
        "system.grains.young_modulus",
        "the Young modulus",
    )?;
    check(
        w,
        (0.0..0.5).contains(&g.poisson_ratio),
        "system.grains.poisson_ratio",
        || {
            format!(
                "the Poisson ratio must lie in [0, 0.5), got {}",
                g.poisson_ratio
            )
        },
    )?;
    check(
        w,
        g.restitution > 0.0 && g.restitution <= 1.0,
        "system.grains.restitution",
        || {
            format!(
                "the restitution coefficient must lie in (0, 1], got {}",
                g.restitution
            )
        },
    )?;
    check(
        w,
        g.friction >= 0.0 && g.friction.is_finite(),
        "system.grains.friction",
        || format!("the friction coefficient must be >= 0, got {}", g.friction),
    )?;
    if let Some(mu) = g.wall_friction {
        check(
            w,
            mu >= 0.0 && mu.is_finite(),
            "system.grains.wall_friction",
            || format!("the wall friction coefficient must be >= 0, got {mu}"),
        )?;
    }
    match (g.damping, g.viscoelastic_eta) {
        (Damping::Viscoelastic, None) => {
            return Err(w.error_at(
                "system.grains.damping",
                ErrorKind::Physics,
                "`damping = \"viscoelastic\"` needs `viscoelastic_eta` (eta_n0 in 1/(m s))".into(),
            ))
        }
        (Damping::Viscoelastic, Some(eta)) => check(
            w,
            eta >= 0.0 && eta.is_finite(),
            "system.grains.viscoelastic_eta",
            || format!("eta_n0 must be >= 0, got {eta}"),
        )?,
        (_, Some(_)) => {
            return Err(w.error_at(
                "system.grains.viscoelastic_eta",
                ErrorKind::Physics,
                "`viscoelastic_eta` applies only to `damping = \"viscoelastic\"`".into(),
            ))
        }
        _ => {}
    }

    let c = &wf.system.container;
    positive(
        w,
        c.radius,
        "system.container.radius",
        "the container radius",
    )?;
    check(
        w,
        c.radius > 2.0 * g.diameter,
        "system.container.radius",
        || {
            format!(
                "the container radius {} m must exceed two grain diameters ({} m)",
                c.radius,
                2.0 * g.diameter
            )
        },
    )?;
    positive(
        w,
        c.height,
        "system.container.height",
        "the container height",
    )?;
    if c.orientation != Orientation::Flat {
        positive(
            w,
            c.cone_apex_height,
            "system.container.cone_apex_height",
            "the cone height",
        )?;
        check(
            w,
            c.cone_apex_height < c.height,
            "system.container.cone_apex_height",
            || {
                format!(
                    "the cone height {} m must be below the lid ({} m)",
                    c.cone_apex_height, c.height
                )
            },
        )?;
        check(
            w,
            c.cap_radius >= 0.5 * g.diameter,
            "system.container.cap_radius",
            || {
                format!(
                "the cap radius {} m is below the grain radius {} m: LAMMPS gives NaN or lost grains at a sharp apex (PITFALLS item 3)",
                c.cap_radius,
                0.5 * g.diameter
            )
            },
        )?;
        check(
            w,
            c.cap_radius < c.radius,
            "system.container.cap_radius",
            || {
                format!(
                    "the cap radius {} m must be below the container radius {} m",
                    c.cap_radius, c.radius
                )
            },
        )?;
    }

    let b = &wf.system.blade;
    if b.enabled {
        positive(w, b.length, "system.blade.length", "the blade length")?;
        positive(
            w,
            b.thickness,
            "system.blade.thickness",
            "the blade thickness",
        )?;
        positive(w, b.height, "system.blade.height", "the blade height")?;
        check(
            w,
            b.length < 2.0 * (c.radius - g.diameter),
            "system.blade.length",
            || {
                format!(
                "the blade ({} m tip to tip) must clear the side wall by a grain diameter (at most {} m)",
                b.length,
                2.0 * (c.radius - g.diameter)
            )
            },
        )?;
        match (b.inertia, b.density) {
            (Some(_), Some(_)) => {
                return Err(w.error_at(
                    "system.blade.density",
                    ErrorKind::Physics,
                    "give the blade's `inertia` or its `density`, not both".into(),
                ))
            }
            (None, None) => {
                return Err(w.error_at(
                    "system.blade",
                    ErrorKind::Physics,
                    "an enabled blade needs `inertia` [kg m^2] or `density` [kg/m^3]".into(),
                ))
            }
            (Some(i), None) => positive(w, i, "system.blade.inertia", "the blade inertia")?,
            (None, Some(rho)) => positive(w, rho, "system.blade.density", "the blade density")?,
        }
        let top = super::floor_top(c) + b.clearance + b.height;
        check(w, top < c.height, "system.blade.height", || {
            format!(
                "the blade's top at {top} m is above the lid at {} m",
                c.height
            )
        })?;
    }

    positive(
        w,
        wf.drive.frequency,
        "drive.frequency",
        "the shaking frequency",
    )?;
    for gamma in wf.drive.gamma.values() {
        check(w, gamma.is_finite() && gamma >= 0.0, "drive.gamma", || {
            format!("Gamma must be >= 0, got {gamma}")
        })?;
    }
    check(
        w,
        !wf.drive.gamma.values().is_empty(),
        "drive.gamma",
        || "the Gamma list is empty".into(),
    )?;

    let r = &wf.run;
    check(w, r.n_grains >= 1, "run.n_grains", || {
        "at least one grain is needed".into()
    })?;
    if let Some(dt) = r.timestep {
        positive(w, dt, "run.timestep", "the time step")?;
    }
    check(
        w,
        r.settle_time >= 0.0 && r.settle_time.is_finite(),
        "run.settle_time",
        || format!("the settling time must be >= 0, got {}", r.settle_time),
    )?;
    positive(w, r.run_time, "run.run_time", "the run time")?;
    positive(
        w,
        r.output_interval,
        "run.output_interval",
        "the output interval",
    )?;
    check(
        w,
        r.output_interval <= r.run_time,
        "run.output_interval",
        || {
            format!(
                "the output interval {} s exceeds the run time {} s",
                r.output_interval, r.run_time
            )
        },
    )?;
    if let Some(v) = r.dump_interval {
        positive(w, v, "run.dump_interval", "the dump interval")?;
    }
    if let Some(v) = r.restart_interval {
        positive(w, v, "run.restart_interval", "the restart interval")?;
    }
    check(w, r.mpi_ranks >= 1, "run.mpi_ranks", || {
        "at least one rank is needed".into()
    })?;

    let a = &wf.analysis;
    for s in &a.series {
        check(w, SERIES.contains(&s.as_str()), "analysis.series", || {
            format!("unknown series `{s}` (known: {})", SERIES.join(", "))
        })?;
    }
    check(w, a.nperseg >= 8, "analysis.nperseg", || {
        format!(
            "a Welch segment needs at least 8 samples, got {}",
            a.nperseg
        )
    })?;
    check(
        w,
        (0.0..1.0).contains(&a.overlap),
        "analysis.overlap",
        || format!("the overlap must lie in [0, 1), got {}", a.overlap),
    )?;
    check(w, a.log_bins >= 1, "analysis.log_bins", || {
        "at least one log bin is needed".into()
    })?;
    for &t in &a.tau_f {
        positive(w, t, "analysis.tau_f", "a filter window tau_f")?;
    }
    if let Some([lo, hi]) = a.omega_ring {
        check(
            w,
            lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi,
            "analysis.omega_ring",
            || format!("the ring [r_min, r_max] needs 0 <= r_min < r_max [m], got [{lo}, {hi}]"),
        )?;
    }
    check(
        w,
        a.omega_ring.is_some() || !a.series.iter().any(|s| s == "omega_ring"),
        "analysis.series",
        || "the series `omega_ring` needs `[analysis] omega_ring = [r_min, r_max]`".into(),
    )?;

    data_sets(w)?;

    let sch = &wf.scheduler;
    let safe_name = |s: &str| {
        !s.is_empty()
            && s.len() <= 64
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
    };
    if let Some(p) = &sch.partition {
        check(w, safe_name(p), "scheduler.partition", || {
            format!("the partition `{p}` may hold only letters, digits, `-`, `_`, `.`")
        })?;
    }
    if let Some(a) = &sch.account {
        check(w, safe_name(a), "scheduler.account", || {
            format!("the account `{a}` may hold only letters, digits, `-`, `_`, `.`")
        })?;
    }
    check(
        w,
        valid_time_limit(&sch.time_limit),
        "scheduler.time_limit",
        || {
            format!(
                "the time limit `{}` must read MM, HH:MM:SS or D-HH:MM:SS",
                sch.time_limit
            )
        },
    )?;
    if let Some(m) = &sch.memory {
        let digits = m.trim_end_matches(['K', 'M', 'G', 'T']);
        check(
            w,
            !digits.is_empty()
                && m.len() - digits.len() <= 1
                && digits.len() <= 9
                && digits.chars().all(|c| c.is_ascii_digit()),
            "scheduler.memory",
            || {
                format!("the memory `{m}` must read digits with an optional unit K, M, G or T (e.g. `4G`)")
            },
        )?;
    }
    check(
        w,
        matches!(sch.launcher.as_str(), "srun" | "mpirun"),
        "scheduler.launcher",
        || {
            format!(
                "the launcher must be `srun` or `mpirun`, got `{}`",
                sch.launcher
            )
        },
    )?;

    let f = &wf.fit;
    for m in &f.models {
        check(w, MODELS.contains(&m.as_str()), "fit.models", || {
            format!("unknown model `{m}` (known: {})", MODELS.join(", "))
        })?;
    }
    for (series, models) in &f.per_series {
        let field = format!("fit.per_series.{series}");
        for m in models {
            check(w, MODELS.contains(&m.as_str()), &field, || {
                format!("unknown model `{m}` (known: {})", MODELS.join(", "))
            })?;
        }
    }
    check(w, f.fmin >= 0.0 && f.fmin.is_finite(), "fit.fmin", || {
        format!("fmin must be >= 0, got {}", f.fmin)
    })?;
    if let Some(fmax) = f.fmax {
        check(w, fmax > f.fmin, "fit.fmax", || {
            format!("fmax {fmax} Hz must exceed fmin {} Hz", f.fmin)
        })?;
    }
    for band in &f.exclude {
        check(
            w,
            band[0] < band[1] && band[0] >= 0.0,
            "fit.exclude",
            || {
                format!(
                    "an excluded band [{}, {}] needs 0 <= lo < hi",
                    band[0], band[1]
                )
            },
        )?;
    }
    Ok(())
}

/// Checks of one resolved point: those that depend on swept values (Gamma, N, time step).
pub fn point(w: &LoadedWorkflow, p: &Point) -> Result<(), ConfigError> {
    // A swept field is located at its sweep axis; others at their own key.
    let at = |field: &str| -> String {
        if p.params.contains_key(field) && field != "drive.gamma" {
            format!("sweep.axes.{field}")
        } else {
            field.to_string()
        }
    };
    let err = |field: &str, message: String| -> ConfigError {
        let f = at(field);
        if let Some(axis) = f.strip_prefix("sweep.axes.") {
            w.error_at_path(
                &["sweep", "axes", axis],
                &f,
                ErrorKind::Physics,
                format!("at point `{}`: {message}", p.id),
            )
        } else {
            w.error_at(
                &f,
                ErrorKind::Physics,
                format!("at point `{}`: {message}", p.id),
            )
        }
    };
    // Re-run the point-independent checks on the swept configuration.
    if !p.params.keys().all(|k| k == "drive.gamma") {
        let swept = LoadedWorkflow {
            path: w.path.clone(),
            source: w.source.clone(),
            workflow: p.config.clone(),
        };
        workflow(&swept).map_err(|e| {
            if p.params.contains_key(&e.field) {
                err(&e.field, e.message)
            } else {
                e
            }
        })?;
    }
    let d = Derived::of(p);
    let cfg = &p.config;
    if cfg.run.n_grains > d.max_grains {
        return Err(err(
            "run.n_grains",
            format!(
                "{} grains cannot fit: the container holds at most {} at random close packing (phi = 0.64, volume {:.3e} m^3)",
                cfg.run.n_grains, d.max_grains, d.container_volume
            ),
        ));
    }
    if let Some(dt) = cfg.run.timestep {
        if dt > d.max_timestep {
            return Err(err(
                "run.timestep",
                format!(
                    "the time step {dt:e} s exceeds the limit {:.3e} s (Hertz contact time {:.3e} s at {:.3} m/s over {STEPS_PER_CONTACT_MIN} steps); recommended {:.3e} s",
                    d.max_timestep, d.contact_time, d.impact_speed, d.recommended_timestep
                ),
            ));
        }
    }
    super::Schedule::of(&cfg.run, d.timestep).map_err(|e| err(e.field, e.message))?;
    if let Some([_, hi]) = cfg.analysis.omega_ring {
        let r = cfg.system.container.radius;
        if hi > r {
            return Err(err(
                "analysis.omega_ring",
                format!("the ring's r_max = {hi} m lies outside the container (radius {r} m)"),
            ));
        }
    }
    if let (Some(bed), Some(path)) = (&cfg.run.initial_bed, &p.initial_bed) {
        // a swept bed is located at its axis
        let swept = p.params.contains_key("run.initial_bed");
        initial_bed(bed, path)
            .map_err(|(field, m)| err(if swept { "run.initial_bed" } else { field }, m))?;
    }
    // the decks insert the grains from their lattice: it fits below the lid (the native
    // engine's own insertion is checked by `config check`'s preflight)
    if cfg.run.engine != super::EngineKind::Native {
        super::insertion_lattice(p).map_err(|(field, why)| err(field, why))?;
    }
    let b = &cfg.system.blade;
    if b.enabled {
        let diameter = cfg.system.grains.diameter;
        let (needed, why) = match cfg.drive.frame {
            Frame::Container => (diameter, "one grain diameter".to_string()),
            Frame::Lab => (diameter + d.amplitude, format!("one grain diameter plus the amplitude A = {:.4e} m (the floor rises towards a blade fixed in the lab)", d.amplitude)),
        };
        if b.clearance <= needed {
            return Err(err(
                "system.blade.clearance",
                format!(
                    "the blade's lower edge must clear the highest floor position by more than {why}: clearance {} m <= {needed:.4e} m (no blade-floor contact is modelled, grains would jam)",
                    b.clearance
                ),
            ));
        }
    }
    Ok(())
}

/// `run.initial_bed`: the file is there and its blake3 is the one the workflow names. Its
/// grains (count, diameter, density, inside this container, clear of walls, blade and each
/// other) are checked where the walls are known, `engine::native::bed_state`, which `config
/// check` and every engine call. Errors: (field, message).
fn initial_bed(bed: &super::schema::InitialBed, path: &Path) -> Result<(), (&'static str, String)> {
    let bytes = std::fs::read(path).map_err(|e| {
        (
            "run.initial_bed.path",
            format!("cannot read the bed {}: {e}", path.display()),
        )
    })?;
    let hash = blake3::hash(&bytes).to_hex().to_string();
    if hash != bed.blake3.trim().to_ascii_lowercase() {
        return Err((
            "run.initial_bed.blake3",
            format!(
                "the bed {} has blake3 {hash}, the workflow names {}: the file changed since the workflow named it (or the workflow names another one)",
                path.display(),
                bed.blake3
            ),
        ));
    }
    Ok(())
}

/// A located error at field `field` of the `k`-th `[[data]]` entry.
fn data_error(w: &LoadedWorkflow, k: usize, field: &str, message: String) -> ConfigError {
    let span = toml_edit::ImDocument::parse(w.source.clone())
        .ok()
        .and_then(|doc| {
            let t = doc.as_item().get("data")?.as_array_of_tables()?.get(k)?;
            let (key, v) = t.get_key_value(field)?;
            key.span().or_else(|| v.span())
        });
    let (line, column) = span.map(|s| line_col(&w.source, s.start)).unwrap_or((0, 0));
    ConfigError {
        file: w.path.clone(),
        line,
        column,
        field: format!("data[{k}].{field}"),
        kind: ErrorKind::Physics,
        message,
    }
}

/// `[[data]]`: ids safe as directory names and unique, known series, Gamma > 0, dt > 0.
fn data_sets(w: &LoadedWorkflow) -> Result<(), ConfigError> {
    let mut seen = std::collections::HashSet::new();
    for (k, d) in w.workflow.data.iter().enumerate() {
        let safe = !d.name.is_empty()
            && d.name.len() <= 100
            && !d.name.starts_with('.')
            && d.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
        if !safe {
            return Err(data_error(
                w,
                k,
                "name",
                format!(
                    "`{}`: an id needs letters, digits, `-`, `_` or `.` (not first)",
                    d.name
                ),
            ));
        }
        if !seen.insert(d.name.clone()) {
            return Err(data_error(
                w,
                k,
                "name",
                format!("the data set `{}` is listed twice", d.name),
            ));
        }
        if d.path.trim().is_empty() {
            return Err(data_error(w, k, "path", "the path is empty".into()));
        }
        if !SERIES.contains(&d.series.as_str()) {
            return Err(data_error(
                w,
                k,
                "series",
                format!(
                    "unknown series `{}` (known: {})",
                    d.series,
                    SERIES.join(", ")
                ),
            ));
        }
        if !(d.gamma.is_finite() && d.gamma > 0.0) {
            return Err(data_error(
                w,
                k,
                "gamma",
                format!("Gamma must be a positive number, got {}", d.gamma),
            ));
        }
        if let Some(dt) = d.dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(data_error(
                    w,
                    k,
                    "dt",
                    format!("the sampling step must be a positive number of seconds, got {dt}"),
                ));
            }
        }
    }
    Ok(())
}

/// Slurm time formats accepted: `MM`, `HH:MM:SS`, `D-HH:MM:SS`.
fn valid_time_limit(t: &str) -> bool {
    let digits = |s: &str, max_len: usize| {
        !s.is_empty() && s.len() <= max_len && s.chars().all(|c| c.is_ascii_digit())
    };
    let hms = |s: &str| {
        let p: Vec<&str> = s.split(':').collect();
        p.len() == 3 && p.iter().all(|x| digits(x, 2)) && p[1] < "60" && p[2] < "60"
    };
    match t.split_once('-') {
        Some((d, rest)) => digits(d, 3) && hms(rest),
        None => digits(t, 6) || hms(t),
    }
}
