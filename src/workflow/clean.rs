//! `shaker clean`: remove the outputs, stamps and markers of a stage and everything downstream:
//! only what the workspace's records say the tool made (each target's record of the files it
//! made, its stamp's outputs, the stage's fixed output names, the temporary files of killed
//! commands), never a file the tool did not write, and never anything outside the workspace.
//! Directories are removed only when left empty.

use super::plan::{Stage, Workspace};
use super::stamp::{read_made, Stamp};
use std::path::{Component, Path, PathBuf};

/// Removes files inside one workspace, collecting what it removed.
struct Remover {
    root: PathBuf,
    removed: Vec<PathBuf>,
}

impl Remover {
    /// Whether `path` lies inside the workspace: its parent directory, links resolved, is in it.
    fn inside(&self, path: &Path) -> bool {
        path.parent()
            .and_then(|d| d.canonicalize().ok())
            .is_some_and(|d| d.starts_with(&self.root))
    }

    /// Remove the file `path` (a link itself, never its target), then the orphaned temporary
    /// files of it, when inside the workspace.
    fn file(&mut self, path: &Path) -> anyhow::Result<()> {
        if !self.inside(path) {
            return Ok(());
        }
        for t in crate::store::remove_orphans(path) {
            self.removed.push(t);
        }
        match path.symlink_metadata() {
            Ok(m) if m.is_dir() => Ok(()),
            Ok(_) => match std::fs::remove_file(path) {
                Ok(()) => {
                    self.removed.push(path.to_path_buf());
                    Ok(())
                }
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
                Err(e) => anyhow::bail!("cannot remove {}: {e}", path.display()),
            },
            Err(_) => Ok(()),
        }
    }

    /// Remove `base/rel` when `rel` is a plain relative path (no `..`, not absolute).
    fn relative(&mut self, base: &Path, rel: &Path) -> anyhow::Result<()> {
        if rel.components().all(|c| matches!(c, Component::Normal(_))) {
            self.file(&base.join(rel))?;
        }
        Ok(())
    }

    /// Remove the empty directories from `dir` up to (not including) the workspace.
    fn prune(&mut self, mut dir: &Path) {
        while self.inside(dir)
            && dir.canonicalize().is_ok_and(|d| d != self.root)
            && std::fs::remove_dir(dir).is_ok()
        {
            self.removed.push(dir.to_path_buf());
            match dir.parent() {
                Some(p) => dir = p,
                None => break,
            }
        }
    }
}

/// Everything recorded for one target: its made files, stamp outputs, fixed outputs, then
/// its stamp and state records.
fn clean_target(
    r: &mut Remover,
    ws: &Workspace,
    p: Option<&crate::config::Point>,
    st: Stage,
) -> anyhow::Result<Vec<PathBuf>> {
    let base = p.map(|p| ws.point_dir(p)).unwrap_or_else(|| ws.dir.clone());
    let stamp = ws.stamp_path(p, st);
    let made = ws.state_path(p, st, "made");
    let mut files: Vec<PathBuf> = read_made(&made).into_iter().collect();
    if let Some(s) = Stamp::read(&stamp) {
        files.extend(s.outputs.keys().map(PathBuf::from));
    }
    files.extend(st.outputs());
    let mut dirs = vec![];
    for f in &files {
        r.relative(&base, f)?;
        dirs.extend(base.join(f).parent().map(Path::to_path_buf));
    }
    for record in [stamp, made, ws.state_path(p, st, "failed")] {
        r.file(&record)?;
        dirs.extend(record.parent().map(Path::to_path_buf));
    }
    Ok(dirs)
}

/// Remove the targets of `from` (and later stages) for every point, and the report; `None`
/// removes every stage. Returns the paths removed.
pub fn clean(ws: &Workspace, from: Option<Stage>) -> anyhow::Result<Vec<PathBuf>> {
    let Ok(root) = ws.dir.canonicalize() else {
        return Ok(vec![]); // no workspace: nothing to clean
    };
    let mut r = Remover {
        root,
        removed: vec![],
    };
    let from = from.unwrap_or(Stage::Deck);
    let mut dirs = vec![];
    for p in &ws.points {
        for st in Stage::POINT.into_iter().filter(|s| *s >= from) {
            dirs.extend(clean_target(&mut r, ws, Some(p), st)?);
        }
    }
    dirs.extend(clean_target(&mut r, ws, None, Stage::Report)?);
    // deepest first, so a directory emptied by its children goes too
    dirs.sort_by_key(|d| std::cmp::Reverse(d.components().count()));
    dirs.dedup();
    for d in &dirs {
        r.prune(d);
    }
    Ok(r.removed)
}
