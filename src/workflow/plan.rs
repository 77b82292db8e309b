//! Targets, their input hashes, and their state on disk.

use super::lock::Owner;
use super::stamp::{combine, hash_of, Stamp};
use crate::config::{DataSet, EngineKind, LoadedWorkflow, OneOrMany, Point};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The per-point stages, in order, and the sweep-wide report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// `point.toml`, the resolved configuration (and the engine's input deck).
    Deck,
    /// The simulation; leaves `run/series.h5`.
    Run,
    /// Spectra and MSDs of the analysed series: `analysis.h5`.
    Spectra,
    /// Langevin fits: `fits.h5` and `fits.json`.
    Fit,
    /// The sweep summary: `report/summary.md`, `report/summary.json`.
    Report,
}

impl Stage {
    pub const POINT: [Stage; 4] = [Stage::Deck, Stage::Run, Stage::Spectra, Stage::Fit];

    pub fn name(self) -> &'static str {
        match self {
            Stage::Deck => "deck",
            Stage::Run => "run",
            Stage::Spectra => "spectra",
            Stage::Fit => "fit",
            Stage::Report => "report",
        }
    }

    pub fn parse(s: &str) -> Option<Stage> {
        [
            Stage::Deck,
            Stage::Run,
            Stage::Spectra,
            Stage::Fit,
            Stage::Report,
        ]
        .into_iter()
        .find(|st| st.name() == s)
    }

    /// Output files relative to the point directory (or the workspace, for the report).
    pub fn outputs(self) -> Vec<PathBuf> {
        match self {
            Stage::Deck => vec!["point.toml".into()],
            Stage::Run => vec![PathBuf::from("run").join(crate::engine::SERIES_FILE)],
            Stage::Spectra => vec!["analysis.h5".into()],
            Stage::Fit => vec!["fits.h5".into(), "fits.json".into()],
            Stage::Report => vec!["report/summary.md".into(), "report/summary.json".into()],
        }
    }
}

/// State of one target.
#[derive(Debug, Clone, PartialEq)]
pub enum TargetState {
    /// Up to date.
    Done,
    /// Has a stamp, but inputs changed (names of the changed components) or an output is damaged.
    Stale(Vec<String>),
    /// Never built.
    Missing,
    /// A live process is building it.
    Running(Owner),
    /// A process started it and died (kill -9, crash, power loss).
    Interrupted(Owner),
    /// The last attempt failed; the first line of its error.
    Failed(String),
}

impl TargetState {
    pub fn label(&self) -> &'static str {
        match self {
            TargetState::Done => "done",
            TargetState::Stale(_) => "stale",
            TargetState::Missing => "missing",
            TargetState::Running(_) => "running",
            TargetState::Interrupted(_) => "interrupted",
            TargetState::Failed(_) => "failed",
        }
    }

    pub fn is_done(&self) -> bool {
        matches!(self, TargetState::Done)
    }
}

/// A loaded workflow, its points and where their files are.
pub struct Workspace {
    pub workflow: LoadedWorkflow,
    pub points: Vec<Point>,
    pub dir: PathBuf,
    /// Engine identity (name and version) per engine kind, looked up once.
    engine_ids: BTreeMap<&'static str, String>,
    /// `[[data]]` sets by point id: their points (in `points`, after the sweep's) import the
    /// file at the run stage instead of running an engine.
    pub data: BTreeMap<String, DataSource>,
    /// Content hash of each data file, read once.
    data_hashes: BTreeMap<String, String>,
}

/// A `[[data]]` entry with its file's path resolved against the workflow file's directory.
#[derive(Debug, Clone)]
pub struct DataSource {
    pub set: DataSet,
    pub path: PathBuf,
}

/// The point of a data set: the sweep's first point's analysis and fit settings, the set's
/// series only (with a blade for `blade`, so it is analysed), its Gamma, seed 0.
fn data_point(base: &Point, d: &DataSet) -> Point {
    let mut config = base.config.clone();
    config.drive.gamma = OneOrMany::One(d.gamma);
    config.analysis.series = vec![d.series.clone()];
    config.system.blade.enabled = d.series == "blade";
    config.data.clear();
    config.run.initial_bed = None;
    Point {
        id: d.name.clone(),
        gamma: d.gamma,
        params: BTreeMap::new(),
        config,
        seed: 0,
        initial_bed: None,
    }
}

/// Section hashes: what of the configuration each stage depends on.
fn section_hashes(p: &Point) -> BTreeMap<&'static str, String> {
    let c = &p.config;
    BTreeMap::from([
        ("system", hash_of(&c.system)),
        ("drive", hash_of(&c.drive)),
        ("run", hash_of(&c.run)),
        ("analysis", hash_of(&c.analysis)),
        ("fit", hash_of(&c.fit)),
    ])
}

impl Workspace {
    /// What the report reads of this workspace: the workflow and every point with its
    /// directory (the report is given data, not the workspace).
    pub fn report_sources(&self) -> crate::report::Sources<'_> {
        crate::report::Sources {
            workflow: &self.workflow,
            points: self
                .points
                .iter()
                .map(|p| crate::report::Source {
                    point: p,
                    dir: self.point_dir(p),
                    is_data: self.data.contains_key(&p.id),
                })
                .collect(),
        }
    }

    /// Load and validate a workflow; engines are identified lazily.
    pub fn open(path: &Path) -> anyhow::Result<Self> {
        let workflow = crate::config::load(path)?;
        let mut points = workflow.points()?;
        let dir = workflow.workspace();
        let base_dir = workflow
            .path
            .parent()
            .unwrap_or(Path::new("."))
            .to_path_buf();
        let mut data = BTreeMap::new();
        for d in &workflow.workflow.data {
            if points.iter().any(|p| p.id == d.name) {
                anyhow::bail!(
                    "{}: the data set `{}` has the id of a sweep point",
                    workflow.path.display(),
                    d.name
                );
            }
            let p = data_point(&points[0], d);
            data.insert(
                p.id.clone(),
                DataSource {
                    set: d.clone(),
                    path: base_dir.join(&d.path),
                },
            );
            points.push(p);
        }
        Ok(Self {
            workflow,
            points,
            dir,
            engine_ids: BTreeMap::new(),
            data,
            data_hashes: BTreeMap::new(),
        })
    }

    pub fn point_dir(&self, p: &Point) -> PathBuf {
        self.dir.join("points").join(&p.id)
    }

    pub fn stamp_path(&self, p: Option<&Point>, stage: Stage) -> PathBuf {
        match p {
            Some(p) => self
                .point_dir(p)
                .join(".stamps")
                .join(format!("{}.json", stage.name())),
            None => self.dir.join(".stamps").join("report.json"),
        }
    }

    pub fn state_path(&self, p: Option<&Point>, stage: Stage, what: &str) -> PathBuf {
        let base = match p {
            Some(p) => self.point_dir(p),
            None => self.dir.clone(),
        };
        base.join(".state").join(format!("{}.{what}", stage.name()))
    }

    /// Identity of the engine binary used by a point: name and version, looked up once per kind.
    pub fn engine_id(&mut self, kind: EngineKind) -> String {
        if let Some(id) = self.engine_ids.get(kind.name()) {
            return id.clone();
        }
        let id = match crate::engine::for_kind(kind, &self.workflow.workflow.engines) {
            Ok(e) => format!(
                "{} {}",
                e.name(),
                e.version().unwrap_or_else(|e| format!("unknown ({e})"))
            ),
            Err(e) => format!("{} unavailable ({e})", kind.name()),
        };
        self.engine_ids.insert(kind.name(), id.clone());
        id
    }

    /// Input components of a point's stage (upstream hashes are the *current* input hashes of
    /// the upstream stage, so a change cascades down before anything is rebuilt).
    pub fn inputs(&mut self, p: &Point, stage: Stage) -> BTreeMap<String, String> {
        let s = section_hashes(p);
        let mut m = BTreeMap::new();
        m.insert("tool".to_string(), code_version(stage));
        match stage {
            Stage::Deck if self.data.contains_key(&p.id) => {
                m.insert("data".into(), hash_of(&self.data[&p.id].set));
            }
            Stage::Run if self.data.contains_key(&p.id) => {
                m.insert("deck".into(), combine(&self.inputs(p, Stage::Deck)));
                m.insert("file".into(), self.data_hash(&p.id));
            }
            Stage::Deck => {
                m.insert("system".into(), s["system"].clone());
                m.insert("drive".into(), s["drive"].clone());
                m.insert("run".into(), s["run"].clone());
                m.insert("seed".into(), p.seed.to_string());
            }
            Stage::Run => {
                m.insert("deck".into(), combine(&self.inputs(p, Stage::Deck)));
                let id = self.engine_id(p.config.run.engine);
                m.insert(
                    "engine".into(),
                    blake3::hash(id.as_bytes()).to_hex().to_string(),
                );
                // the native sampler computes omega_ring: part of the run only when it is set,
                // so workspaces without it do not rerun
                if let Some(ring) = p.config.analysis.omega_ring {
                    m.insert("omega_ring".into(), hash_of(&ring));
                }
            }
            Stage::Spectra => {
                m.insert("run".into(), combine(&self.inputs(p, Stage::Run)));
                m.insert("analysis".into(), s["analysis"].clone());
            }
            Stage::Fit => {
                m.insert("spectra".into(), combine(&self.inputs(p, Stage::Spectra)));
                m.insert("fit".into(), s["fit"].clone());
            }
            Stage::Report => {
                m.insert("fit".into(), combine(&self.inputs(p, Stage::Fit)));
            }
        }
        m
    }

    /// blake3 of a data set's file (read once; `unreadable` when it cannot be read, so the
    /// run stage then fails with the reader's message).
    fn data_hash(&mut self, id: &str) -> String {
        if let Some(h) = self.data_hashes.get(id) {
            return h.clone();
        }
        let h = match std::fs::File::open(&self.data[id].path) {
            Ok(mut f) => {
                let mut hasher = blake3::Hasher::new();
                match std::io::copy(&mut f, &mut hasher) {
                    Ok(_) => hasher.finalize().to_hex().to_string(),
                    Err(_) => "unreadable".into(),
                }
            }
            Err(_) => "unreadable".into(),
        };
        self.data_hashes.insert(id.to_string(), h.clone());
        h
    }

    /// Inputs of the sweep-wide report: every point's fit hash.
    pub fn report_inputs(&mut self) -> BTreeMap<String, String> {
        let points = self.points.clone();
        let mut m = BTreeMap::new();
        m.insert("tool".to_string(), code_version(Stage::Report));
        for p in &points {
            m.insert(
                format!("fit:{}", p.id),
                combine(&self.inputs(p, Stage::Fit)),
            );
        }
        m
    }

    /// State of a target from its stamp and markers; never reads the outputs themselves beyond
    /// their sizes.
    pub fn state(&mut self, p: Option<&Point>, stage: Stage) -> TargetState {
        if let Some(owner) = Owner::read(&self.state_path(p, stage, "running")) {
            return if owner.alive() {
                TargetState::Running(owner)
            } else {
                TargetState::Interrupted(owner)
            };
        }
        let inputs = match p {
            Some(p) => self.inputs(p, stage),
            None => self.report_inputs(),
        };
        let base = p
            .map(|p| self.point_dir(p))
            .unwrap_or_else(|| self.dir.clone());
        match Stamp::read(&self.stamp_path(p, stage)) {
            Some(stamp) if stamp.hash == combine(&inputs) => match stamp.damaged_output(&base) {
                None => TargetState::Done,
                Some(out) => TargetState::Stale(vec![format!("output {out} missing or changed")]),
            },
            Some(stamp) => TargetState::Stale(stamp.changed_inputs(&inputs)),
            None => match std::fs::read_to_string(self.state_path(p, stage, "failed")) {
                Ok(msg) => TargetState::Failed(super::stamp::failure_line(&msg)),
                Err(_) => TargetState::Missing,
            },
        }
    }
}

/// Version of the code that makes a stage's output. The expensive stages carry the version of
/// their own code only: the deck stage the deck generator's ([`crate::deck::VERSION`]), the run
/// stage the engines' output format ([`crate::engine::OUTPUT_VERSION`]; the engine binary's
/// identity, for the native engine [`crate::dem::VERSION`], is a separate input), so that a
/// release that changes only the fitter does not rerun weeks of simulation. The cheap analysis
/// stages carry the tool's version.
pub fn code_version(stage: Stage) -> String {
    match stage {
        Stage::Deck => format!("deck {}", crate::deck::VERSION),
        Stage::Run => format!("output {}", crate::engine::OUTPUT_VERSION),
        Stage::Spectra | Stage::Fit | Stage::Report => env!("CARGO_PKG_VERSION").to_string(),
    }
}
