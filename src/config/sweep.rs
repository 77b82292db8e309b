//! Sweep resolution: the `drive.gamma` list and the `[sweep]` axes become points, each a full
//! workflow with scalar values, a stable id and its own seed.

use super::error::{ConfigError, ErrorKind};
use super::schema::{OneOrMany, SweepMode, Workflow};
use super::{Derived, LoadedWorkflow};
use std::collections::BTreeMap;

/// One resolved sweep point.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Stable id made from the swept values, e.g. `gamma-39.8` or `gamma-39.8_run.n_grains-500`;
    /// safe as a directory name.
    pub id: String,
    /// Reduced acceleration of this point.
    pub gamma: f64,
    /// The swept fields and their values at this point (dotted path -> value).
    pub params: BTreeMap<String, toml::Value>,
    /// The full configuration at this point (`drive.gamma` is a single value).
    pub config: Workflow,
    /// Seed of this point: blake3 of (workflow seed, point id), first 8 bytes.
    pub seed: u64,
    /// Where `run.initial_bed` is: its path resolved against the workflow file's directory
    /// (the configuration keeps the path as written, so moving a workspace keeps its hashes).
    pub initial_bed: Option<std::path::PathBuf>,
}

impl Point {
    /// Derived values (amplitude, contact time, time step...).
    pub fn derived(&self) -> Derived {
        Derived::of(self)
    }

    /// The step schedule of this point ([`super::Schedule::of`] at the derived time step).
    pub fn schedule(&self) -> Result<super::Schedule, super::ScheduleError> {
        super::Schedule::of(&self.config.run, self.derived().timestep)
    }

    /// Content hash of the resolved configuration of this point (blake3 hex of its canonical
    /// JSON form). Two points with the same physics and run settings share it.
    pub fn config_hash(&self) -> String {
        let json = serde_json::to_string(&self.config).expect("config serialises");
        blake3::hash(json.as_bytes()).to_hex().to_string()
    }

    /// The resolved configuration as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(&self.config).expect("config serialises")
    }
}

/// Seed of a point: the first 8 bytes of blake3("shaker-seed" | workflow seed | id).
pub fn point_seed(workflow_seed: u64, id: &str) -> u64 {
    let mut h = blake3::Hasher::new();
    h.update(b"shaker-seed");
    h.update(&workflow_seed.to_le_bytes());
    h.update(id.as_bytes());
    let bytes = h.finalize();
    u64::from_le_bytes(bytes.as_bytes()[..8].try_into().expect("8 bytes"))
}

/// A swept value in a point id; a table that names a file (`run.initial_bed`) by that file's
/// stem.
pub fn value_label(v: &toml::Value) -> String {
    let file_stem = v
        .get("path")
        .and_then(toml::Value::as_str)
        .and_then(|p| std::path::Path::new(p).file_stem());
    if let Some(stem) = file_stem {
        return stem.to_string_lossy().into_owned();
    }
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => format!("{i}"),
        toml::Value::Boolean(b) => format!("{b}"),
        other => other.to_string(),
    }
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Set a dotted path in a TOML value tree; the error is the first missing table.
fn set_path(root: &mut toml::Value, path: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = path.split('.').collect();
    let mut cur = root;
    for (i, part) in parts.iter().enumerate() {
        let table = cur.as_table_mut().ok_or_else(|| parts[..i].join("."))?;
        if i + 1 == parts.len() {
            if !table.contains_key(*part) && !optional_leaf(path) {
                return Err(path.to_string());
            }
            table.insert(part.to_string(), value);
            return Ok(());
        }
        cur = table.get_mut(*part).ok_or_else(|| parts[..=i].join("."))?;
    }
    Ok(())
}

/// Fields that are `Option`s and therefore absent from the serialised defaults.
fn optional_leaf(path: &str) -> bool {
    matches!(
        path,
        "run.timestep"
            | "run.dump_interval"
            | "run.restart_interval"
            | "fit.fmax"
            | "system.blade.inertia"
            | "system.blade.density"
            | "system.grains.viscoelastic_eta"
            | "system.grains.wall_friction"
            | "run.initial_bed"
    )
}

/// Expand the sweep of a loaded workflow into points (not yet physically validated).
pub fn resolve(w: &LoadedWorkflow) -> Result<Vec<Point>, ConfigError> {
    let wf = &w.workflow;
    let mut axes: Vec<(String, Vec<toml::Value>)> = vec![(
        "gamma".into(),
        wf.drive
            .gamma
            .values()
            .into_iter()
            .map(toml::Value::Float)
            .collect(),
    )];
    for (k, v) in &wf.sweep.axes {
        if k == "drive.gamma" {
            return Err(w.error_at_path(
                &["sweep", "axes", k],
                &format!("sweep.axes.{k}"),
                ErrorKind::Physics,
                "sweep Gamma with the `drive.gamma` list, not in [sweep]".into(),
            ));
        }
        if v.is_empty() {
            return Err(w.error_at_path(
                &["sweep", "axes", k],
                &format!("sweep.axes.{k}"),
                ErrorKind::Physics,
                "a sweep axis needs at least one value".into(),
            ));
        }
        axes.push((k.clone(), v.clone()));
    }
    let combos: Vec<Vec<usize>> = match wf.sweep.mode {
        SweepMode::Product => {
            let mut combos = vec![vec![]];
            for (_, vals) in &axes {
                combos = combos
                    .into_iter()
                    .flat_map(|c| {
                        (0..vals.len()).map(move |i| {
                            let mut c = c.clone();
                            c.push(i);
                            c
                        })
                    })
                    .collect();
            }
            combos
        }
        SweepMode::Zip => {
            let n = axes[0].1.len();
            let extra_len = axes.iter().map(|a| a.1.len()).max().unwrap_or(n);
            let n = if n == 1 { extra_len } else { n };
            for (k, vals) in &axes {
                if vals.len() != n && vals.len() != 1 {
                    let field = if k == "gamma" {
                        "drive.gamma".to_string()
                    } else {
                        format!("sweep.axes.{k}")
                    };
                    return Err(w.error_at(
                        &field,
                        ErrorKind::Physics,
                        format!(
                            "zipped sweep axes must have one length: this one has {} values, others {n}",
                            vals.len()
                        ),
                    ));
                }
            }
            (0..n)
                .map(|i| {
                    axes.iter()
                        .map(|(_, v)| if v.len() == 1 { 0 } else { i })
                        .collect()
                })
                .collect()
        }
    };
    let base = toml::Value::try_from(wf).expect("workflow serialises");
    let mut points = Vec::with_capacity(combos.len());
    for combo in combos {
        let mut tree = base.clone();
        let mut params = BTreeMap::new();
        let mut id_parts = Vec::new();
        let mut gamma = 0.0;
        for ((name, vals), &i) in axes.iter().zip(&combo) {
            let v = vals[i].clone();
            let path = if name == "gamma" {
                "drive.gamma".to_string()
            } else {
                name.clone()
            };
            if name == "gamma" {
                gamma = v.as_float().unwrap_or(0.0);
            }
            let short = path.rsplit('.').next().unwrap_or(&path);
            id_parts.push(format!("{}-{}", short, sanitize(&value_label(&v))));
            set_path(&mut tree, &path, v.clone()).map_err(|missing| {
                w.error_at_path(
                    &["sweep", "axes", name],
                    &format!("sweep.axes.{name}"),
                    ErrorKind::UnknownKey,
                    format!("`{missing}` is not a field of the workflow schema"),
                )
            })?;
            params.insert(path, v);
        }
        let config: Workflow = tree.try_into().map_err(|e: toml::de::Error| {
            w.error_at_path(
                &["sweep", "axes"],
                "sweep.axes",
                ErrorKind::Type,
                format!("a swept value does not fit its field: {}", e.message()),
            )
        })?;
        let id = id_parts.join("_");
        let seed = point_seed(config.run.seed, &id);
        let mut config = config;
        config.drive.gamma = OneOrMany::One(gamma);
        let initial_bed = config
            .run
            .initial_bed
            .as_ref()
            .map(|b| w.base_dir().join(&b.path));
        points.push(Point {
            id,
            gamma,
            params,
            config,
            seed,
            initial_bed,
        });
    }
    let mut seen = std::collections::HashSet::new();
    for p in &points {
        if !seen.insert(p.id.clone()) {
            return Err(w.error_at(
                "drive.gamma",
                ErrorKind::Physics,
                format!("the sweep lists point `{}` twice", p.id),
            ));
        }
    }
    Ok(points)
}
