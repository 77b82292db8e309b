//! Checkpoints: the complete dynamic state (grains with forces and torques, the pair list with
//! its reference positions and contact history, wall and blade histories, the blade, the step
//! counter) plus caller sections (e.g. how many samples are already in the series file), so
//! that a run resumed from one continues bit for bit as the uninterrupted run. Binary, little endian, ending with a
//! blake3 checksum of everything before it; written under a temporary name and renamed.
//!
//! Layout: magic `SHAKDEM1`, tag (u64 length + UTF-8), then u64/f64 arrays each preceded by its
//! length, then 32 checksum bytes.

use super::blade::BladeState;
use super::sim::Simulation;
use super::vec3::V3;
use std::io::Write;
use std::path::Path;

const MAGIC: &[u8; 8] = b"SHAKDEM1";

struct W(Vec<u8>);
impl W {
    fn u(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    fn fs(&mut self, v: &[f64]) {
        self.u(v.len() as u64);
        v.iter().for_each(|x| self.f(*x));
    }
    fn v3(&mut self, v: &[V3]) {
        self.u(v.len() as u64);
        v.iter().flatten().for_each(|x| self.f(*x));
    }
    fn us(&mut self, v: &[u64]) {
        self.u(v.len() as u64);
        v.iter().for_each(|x| self.u(*x));
    }
}

struct R<'a> {
    b: &'a [u8],
    at: usize,
}
impl R<'_> {
    fn u(&mut self) -> Result<u64, String> {
        let s = self
            .b
            .get(self.at..self.at + 8)
            .ok_or_else(|| format!("truncated at byte {}", self.at))?;
        self.at += 8;
        Ok(u64::from_le_bytes(s.try_into().expect("8 bytes")))
    }
    fn f(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u()?))
    }
    fn len(&mut self, unit: usize) -> Result<usize, String> {
        let n = self.u()? as usize;
        if n.saturating_mul(unit) > self.b.len() {
            return Err(format!("bad length {n} at byte {}", self.at - 8));
        }
        Ok(n)
    }
    fn fs(&mut self) -> Result<Vec<f64>, String> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f()).collect()
    }
    fn v3(&mut self) -> Result<Vec<V3>, String> {
        let n = self.len(24)?;
        (0..n)
            .map(|_| Ok([self.f()?, self.f()?, self.f()?]))
            .collect()
    }
    fn us(&mut self) -> Result<Vec<u64>, String> {
        let n = self.len(8)?;
        (0..n).map(|_| self.u()).collect()
    }
}

/// Write a checkpoint of `sim` with caller sections `extra` to `path` (atomically).
pub fn save(path: &Path, sim: &Simulation, tag: &str, extra: &[&[f64]]) -> std::io::Result<()> {
    let bytes = encode(sim, tag, extra);
    let tmp = path.with_extension("tmp");
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(&bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

/// The bytes of a checkpoint of `sim`: what [`save`] writes, and the simulation's own
/// snapshot in memory (`Simulation::run`).
pub fn encode(sim: &Simulation, tag: &str, extra: &[&[f64]]) -> Vec<u8> {
    let mut w = W(Vec::with_capacity(1 << 20));
    w.0.extend_from_slice(MAGIC);
    w.u(tag.len() as u64);
    w.0.extend_from_slice(tag.as_bytes());
    w.u(sim.step);
    w.f(sim.t0);
    let s = &sim.state;
    w.us(&s.id);
    for a in [&s.x, &s.v, &s.omega, &s.f, &s.torque] {
        w.v3(a);
    }
    w.fs(&s.radius);
    w.fs(&s.mass);
    w.v3(&sim.nbr.x_ref);
    let pairs: Vec<u64> = sim
        .nbr
        .pairs
        .iter()
        .map(|p| (p[0] as u64) << 32 | p[1] as u64)
        .collect();
    w.us(&pairs);
    w.v3(&sim.nbr.hist);
    w.u(sim.nbr.builds);
    w.v3(&sim.wall_hist);
    match sim.blade {
        Some(b) => {
            w.u(1);
            w.f(b.theta);
            w.f(b.omega);
            w.f(b.torque);
        }
        None => w.u(0),
    }
    w.v3(&sim.blade_hist);
    if !sim.blade_ids.is_empty() {
        // a blade of spheres only: other checkpoints keep their layout
        w.us(&sim.blade_ids.iter().map(|&i| i as u64).collect::<Vec<_>>());
    }
    w.u(extra.len() as u64);
    for e in extra {
        w.fs(e);
    }
    let h = blake3::hash(&w.0);
    w.0.extend_from_slice(h.as_bytes());
    w.0
}

/// Check the magic and checksum of a checkpoint's bytes; its tag and a reader at the step.
fn open(b: &[u8]) -> Result<(&str, R<'_>), String> {
    if b.len() < 40 || &b[..8] != MAGIC {
        return Err("not a shaker DEM checkpoint".into());
    }
    let (body, sum) = b.split_at(b.len() - 32);
    if blake3::hash(body).as_bytes() != sum {
        return Err("checksum mismatch (file truncated or corrupted)".into());
    }
    let mut r = R { b: body, at: 8 };
    let tl = r.len(1)?;
    let t = std::str::from_utf8(&body[r.at..r.at + tl]).map_err(|e| e.to_string())?;
    r.at += tl;
    Ok((t, r))
}

/// The tag and the step of the checkpoint at `path` (checked as [`load`] checks it), without
/// restoring it.
pub fn header(path: &Path) -> Result<(String, u64), String> {
    let err = |m: String| format!("{}: {m}", path.display());
    let b = std::fs::read(path).map_err(|e| err(e.to_string()))?;
    let (t, mut r) = open(&b).map_err(err)?;
    let step = r.u().map_err(err)?;
    Ok((t.to_string(), step))
}

/// Restore a checkpoint into `sim` (set up with the same parameters and grain count); returns
/// the caller sections. Errors name the file and what is wrong.
pub fn load(path: &Path, sim: &mut Simulation, tag: &str) -> Result<Vec<Vec<f64>>, String> {
    let b = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    decode(&b, sim, tag).map_err(|m| format!("{}: {m}", path.display()))
}

/// Restore `sim` from the bytes of a checkpoint ([`encode`]) written with `tag`; returns the
/// caller sections.
pub fn decode(b: &[u8], sim: &mut Simulation, tag: &str) -> Result<Vec<Vec<f64>>, String> {
    let (t, mut r) = open(b)?;
    if t != tag {
        return Err(format!(
            "written for another run configuration (tag {t:?}, expected {tag:?}): \
             remove it to start this run over"
        ));
    }
    let mut go = || -> Result<Vec<Vec<f64>>, String> {
        let step = r.u()?;
        let t0 = r.f()?;
        let id = r.us()?;
        let n = sim.state.len();
        if id.len() != n {
            return Err(format!("{} grains, the run has {n}", id.len()));
        }
        let s = &mut sim.state;
        s.id = id;
        s.x = r.v3()?;
        s.v = r.v3()?;
        s.omega = r.v3()?;
        s.f = r.v3()?;
        s.torque = r.v3()?;
        s.radius = r.fs()?;
        s.mass = r.fs()?;
        sim.nbr.x_ref = r.v3()?;
        sim.nbr.pairs = r
            .us()?
            .iter()
            .map(|p| [(p >> 32) as u32, (*p & 0xffff_ffff) as u32])
            .collect();
        sim.nbr.hist = r.v3()?;
        sim.nbr.builds = r.u()?;
        sim.wall_hist = r.v3()?;
        sim.blade = match r.u()? {
            1 => Some(BladeState {
                theta: r.f()?,
                omega: r.f()?,
                torque: r.f()?,
            }),
            _ => None,
        };
        sim.blade_hist = r.v3()?;
        if !sim.blade_ids.is_empty() {
            sim.blade_ids = r
                .us()?
                .iter()
                .map(|&i| u16::try_from(i).map_err(|_| format!("blade sphere id {i}")))
                .collect::<Result<_, _>>()?;
        }
        let ne = r.u()? as usize;
        let extra = (0..ne).map(|_| r.fs()).collect::<Result<Vec<_>, _>>()?;
        sim.step = step;
        sim.t0 = t0;
        Ok(extra)
    };
    let extra = go()?;
    if sim.nbr.hist.len() != sim.nbr.pairs.len()
        || sim.wall_hist.len() != sim.state.len() * super::walls::MAX_FACES
        || sim.blade_hist.len() != sim.state.len() * super::sim::blade_slots(&sim.params)
        || sim.blade_ids.len() != sim.state.len() * super::sim::sphere_slots(&sim.params)
    {
        return Err("inconsistent array lengths".into());
    }
    sim.nbr.rebuild_csr_only(sim.state.len());
    sim.resize_scratch();
    Ok(extra)
}
