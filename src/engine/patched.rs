//! A patched LAMMPS built from Debian's own source package.
//!
//! Steps of [`build`]:
//! 1. fetch `lammps` [`VERSION`] with `apt-get source` through a PRIVATE apt configuration
//!    (`Dir::Etc::SourceList`, `Dir::Etc::SourceParts`, `Dir::State::Lists`, `Dir::Cache` all
//!    under the cache directory) holding one `deb-src` line for the mirror the system's own
//!    `deb` entry uses; the system's apt configuration is never written;
//! 2. unpack it with `dpkg-source -x` (Debian's quilt series applied);
//! 3. apply `patches/*.patch` in name order with `patch -p1`;
//! 4. configure a serial (no MPI, no OpenMP) CMake build with only GRANULAR and RIGID and build
//!    it with `nice -n 19` and `-j2` into `<cache>/lammps-<key>/`, where the key hashes the
//!    `.dsc` (which names the tarballs' checksums), the patches and the CMake options;
//! 5. register the binary in `<cache>/patched-lammps.json`, which [`registered`] and
//!    [`resolve_lammps_binary`] read (`lammps = "patched"` in `[engines]`).
//!
//! A build whose key already has a finished build directory is skipped.

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufReader, IsTerminal};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// Debian source package.
pub const PACKAGE: &str = "lammps";
/// Debian version of the source package (bookworm): LAMMPS 29Sep2021 update 2.
pub const VERSION: &str = "20220106.git7586adbb6a+ds1-2";
/// Upstream directory name that `dpkg-source -x` creates.
const SOURCE_DIR: &str = "lammps-20220106.git7586adbb6a+ds1";
/// Name of the binary (`LAMMPS_MACHINE=shaker`).
pub const BINARY: &str = "lmp_shaker";
/// Registration file inside the cache root.
pub const REGISTRY_FILE: &str = "patched-lammps.json";

/// CMake options: serial, only the packages the decks and the audit use, nothing else.
pub const CMAKE_OPTIONS: &[&str] = &[
    "-DCMAKE_BUILD_TYPE=Release",
    "-DLAMMPS_MACHINE=shaker",
    "-DBUILD_MPI=off",
    "-DBUILD_OMP=off",
    "-DCMAKE_DISABLE_FIND_PACKAGE_MPI=TRUE",
    "-DCMAKE_DISABLE_FIND_PACKAGE_OpenMP=TRUE",
    "-DBUILD_SHARED_LIBS=off",
    "-DBUILD_DOC=off",
    "-DENABLE_TESTING=off",
    "-DBUILD_TOOLS=off",
    "-DBUILD_LAMMPS_SHELL=off",
    "-DWITH_JPEG=off",
    "-DWITH_PNG=off",
    "-DWITH_FFMPEG=off",
    "-DWITH_GZIP=off",
    "-DPKG_GRANULAR=on",
    "-DPKG_RIGID=on",
];

/// Tools the build calls (Debian packages: apt, dpkg-dev, patch, xz-utils, cmake, g++, make).
pub const TOOLS: &[&str] = &[
    "apt-get",
    "dpkg-source",
    "patch",
    "xz",
    "cmake",
    "c++",
    "make",
    "nice",
];

/// One `deb` entry of the system's apt sources.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AptSource {
    pub uri: String,
    pub suite: String,
    pub components: Vec<String>,
    pub signed_by: Option<String>,
}

impl AptSource {
    /// The one-line `deb-src` entry for the same mirror, suite and components.
    pub fn deb_src_line(&self) -> String {
        let opts = match &self.signed_by {
            Some(k) => format!("[signed-by={k}] "),
            None => String::new(),
        };
        format!(
            "deb-src {opts}{} {} {}\n",
            self.uri,
            self.suite,
            self.components.join(" ")
        )
    }
}

/// `deb` entries of a deb822 `.sources` file (stanzas separated by blank lines; one entry per
/// URI x suite; `Enabled: no` stanzas skipped).
pub fn parse_deb822(text: &str) -> Vec<AptSource> {
    let mut out = Vec::new();
    for stanza in text.split("\n\n") {
        let mut fields = std::collections::HashMap::new();
        for line in stanza.lines() {
            let line = line.trim_end();
            if line.starts_with('#') || line.is_empty() {
                continue;
            }
            if let Some((k, v)) = line.split_once(':') {
                fields.insert(k.trim().to_ascii_lowercase(), v.trim().to_string());
            }
        }
        let words = |k: &str| -> Vec<String> {
            fields
                .get(k)
                .map(|v| v.split_whitespace().map(String::from).collect())
                .unwrap_or_default()
        };
        if !words("types").iter().any(|t| t == "deb") {
            continue;
        }
        if fields
            .get("enabled")
            .is_some_and(|v| v.eq_ignore_ascii_case("no"))
        {
            continue;
        }
        let signed_by = fields.get("signed-by").cloned();
        for uri in words("uris") {
            for suite in words("suites") {
                out.push(AptSource {
                    uri: uri.clone(),
                    suite,
                    components: words("components"),
                    signed_by: signed_by.clone(),
                });
            }
        }
    }
    out
}

/// `deb` entries of a one-line `sources.list` file (`deb [opts] uri suite components...`).
pub fn parse_one_line(text: &str) -> Vec<AptSource> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        let Some(rest) = line.strip_prefix("deb ") else {
            continue;
        };
        let mut rest = rest.trim();
        let mut signed_by = None;
        if let Some(r) = rest.strip_prefix('[') {
            let Some((opts, after)) = r.split_once(']') else {
                continue;
            };
            for o in opts.split_whitespace() {
                if let Some(v) = o.strip_prefix("signed-by=") {
                    signed_by = Some(v.to_string());
                }
            }
            rest = after.trim();
        }
        let w: Vec<&str> = rest.split_whitespace().collect();
        if w.len() >= 2 {
            out.push(AptSource {
                uri: w[0].to_string(),
                suite: w[1].to_string(),
                components: w[2..].iter().map(|s| s.to_string()).collect(),
                signed_by,
            });
        }
    }
    out
}

/// The entry to fetch sources from: the first `deb` entry of a release suite (no `-updates`,
/// `-security`, `-backports` suffix) that has the `main` component.
pub fn pick_mirror(entries: &[AptSource]) -> Option<AptSource> {
    entries
        .iter()
        .find(|e| !e.suite.contains('-') && e.components.iter().any(|c| c == "main"))
        .cloned()
}

/// `deb` entries of the system's apt configuration (read only): `/etc/apt/sources.list` and
/// `/etc/apt/sources.list.d/*.list|*.sources`.
pub fn system_sources(etc_apt: &Path) -> Result<Vec<AptSource>> {
    let mut out = Vec::new();
    let main = etc_apt.join("sources.list");
    if main.is_file() {
        let t = std::fs::read_to_string(&main).with_context(|| main.display().to_string())?;
        out.extend(parse_one_line(&t));
    }
    let dir = etc_apt.join("sources.list.d");
    if dir.is_dir() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .with_context(|| dir.display().to_string())?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        files.sort();
        for f in files {
            let ext = f.extension().and_then(|e| e.to_str()).unwrap_or("");
            if ext != "list" && ext != "sources" {
                continue;
            }
            let t = std::fs::read_to_string(&f).with_context(|| f.display().to_string())?;
            if ext == "list" {
                out.extend(parse_one_line(&t));
            } else {
                out.extend(parse_deb822(&t));
            }
        }
    }
    Ok(out)
}

/// The cache root: `$SHAKER_CACHE_DIR`, else `$XDG_CACHE_HOME/shaker`, else `~/.cache/shaker`.
pub fn default_cache_root() -> PathBuf {
    if let Some(d) = std::env::var_os("SHAKER_CACHE_DIR").filter(|v| !v.is_empty()) {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME").filter(|v| !v.is_empty()) {
        return PathBuf::from(d).join("shaker");
    }
    let home = std::env::var_os("HOME").unwrap_or_else(|| "/tmp".into());
    PathBuf::from(home).join(".cache").join("shaker")
}

/// The `patches/` directory of the crate (the repository's own).
pub fn default_patches_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("patches")
}

/// `*.patch` files of `dir`, sorted by name (the order they are applied in).
pub fn list_patches(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading patch directory {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "patch"))
        .collect();
    v.sort();
    if v.is_empty() {
        bail!("no *.patch files in {}", dir.display());
    }
    Ok(v)
}

/// The diff part of a patch file: from its first `--- ` line on (the header before it is
/// documentation and does not change the build).
pub fn patch_body(bytes: &[u8]) -> &[u8] {
    let mut at = 0;
    for line in bytes.split_inclusive(|b| *b == b'\n') {
        if line.starts_with(b"--- ") {
            return &bytes[at..];
        }
        at += line.len();
    }
    bytes
}

/// Build key: blake3 over the `.dsc`, each patch (name and diff body, see [`patch_body`]) and
/// the CMake options, first 16 hex digits.
pub fn build_key(dsc: &[u8], patches: &[(String, Vec<u8>)]) -> String {
    let mut h = blake3::Hasher::new();
    h.update(b"shaker-patched-lammps-v2\0");
    h.update(dsc);
    for (name, bytes) in patches {
        let body = patch_body(bytes);
        h.update(b"\0patch\0");
        h.update(name.as_bytes());
        h.update(b"\0");
        h.update(&(body.len() as u64).to_le_bytes());
        h.update(body);
    }
    for o in CMAKE_OPTIONS {
        h.update(b"\0cmake\0");
        h.update(o.as_bytes());
    }
    h.finalize().to_hex()[..16].to_string()
}

/// Options of [`build`].
#[derive(Debug, Clone)]
pub struct BuildOptions {
    pub cache_root: PathBuf,
    pub patches_dir: PathBuf,
    /// `make -j` (2 on the shared machine).
    pub jobs: u32,
    /// Rebuild even if a finished build with the same key exists.
    pub force: bool,
    /// Progress bar (only when stderr is a terminal).
    pub progress: bool,
}

impl Default for BuildOptions {
    fn default() -> Self {
        Self {
            cache_root: default_cache_root(),
            patches_dir: default_patches_dir(),
            jobs: 2,
            force: false,
            progress: std::io::stderr().is_terminal(),
        }
    }
}

/// A finished build, as recorded in `<build>/build-info.json` and the registry file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct BuiltEngine {
    pub binary: PathBuf,
    pub key: String,
    pub build_dir: PathBuf,
    pub debian_version: String,
    pub patches: Vec<String>,
    /// Wall-clock seconds of the configure + compile of the build that made it.
    pub build_seconds: f64,
    /// True when this call found the build finished and skipped it.
    #[serde(skip)]
    pub reused: bool,
}

fn step(msg: &str) {
    eprintln!("shaker engine build: {msg}");
}

fn run_checked(cmd: &mut Command, what: &str, log: Option<&Path>) -> Result<()> {
    let out = cmd
        .stdin(Stdio::null())
        .output()
        .with_context(|| format!("{what}: cannot start {:?}", cmd.get_program()))?;
    if let Some(l) = log {
        let mut text = out.stdout.clone();
        text.extend_from_slice(&out.stderr);
        std::fs::write(l, text).with_context(|| l.display().to_string())?;
    }
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = err.lines().rev().take(15).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        bail!(
            "{what} failed ({}){}:\n{}",
            out.status,
            log.map(|l| format!(", log {}", l.display()))
                .unwrap_or_default(),
            tail.join("\n")
        );
    }
    Ok(())
}

fn which(tool: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(tool).is_file()))
}

/// Fail early, naming the Debian packages to install, when a tool is missing.
pub fn check_tools() -> Result<()> {
    let missing: Vec<&str> = TOOLS.iter().copied().filter(|t| !which(t)).collect();
    if !missing.is_empty() {
        bail!(
            "missing tools for the patched LAMMPS build: {} (apt-get install cmake g++ make dpkg-dev patch xz-utils)",
            missing.join(", ")
        );
    }
    Ok(())
}

/// Fetch Debian's source package into `<root>/debian-src/` (skipped when the `.dsc` and its
/// tarballs are there) and return the `.dsc` path.
pub fn fetch_source(root: &Path) -> Result<PathBuf> {
    let src = root.join("debian-src");
    let dsc = src.join(format!("{PACKAGE}_{VERSION}.dsc"));
    let upstream = VERSION.rsplit_once('-').map(|v| v.0).unwrap_or(VERSION);
    let orig = src.join(format!("{PACKAGE}_{upstream}.orig.tar.xz"));
    if dsc.is_file() && orig.is_file() {
        return Ok(dsc);
    }
    let mirror = pick_mirror(&system_sources(Path::new("/etc/apt"))?).context(
        "no Debian `deb` entry with a release suite and `main` in /etc/apt/sources.list(.d)",
    )?;
    let apt = root.join("apt");
    for d in ["parts", "lists/partial", "cache/archives/partial"] {
        std::fs::create_dir_all(apt.join(d)).with_context(|| apt.join(d).display().to_string())?;
    }
    let list = apt.join("sources.list");
    std::fs::write(&list, mirror.deb_src_line()).with_context(|| list.display().to_string())?;
    step(&format!(
        "private apt source: {}",
        mirror.deb_src_line().trim()
    ));
    let opts = [
        format!("Dir::Etc::SourceList={}", list.display()),
        format!("Dir::Etc::SourceParts={}", apt.join("parts").display()),
        format!("Dir::State::Lists={}", apt.join("lists").display()),
        format!("Dir::Cache={}", apt.join("cache").display()),
    ];
    let apt_get = |args: &[&str]| {
        let mut c = crate::spawn::command("apt-get");
        for o in &opts {
            c.arg("-o").arg(o);
        }
        c.args(["-q", "-o", "APT::Sandbox::User=root"]).args(args);
        c.env("DEBIAN_FRONTEND", "noninteractive");
        c
    };
    step("apt-get update (private lists)");
    run_checked(&mut apt_get(&["update"]), "apt-get update", None)?;
    std::fs::create_dir_all(&src).with_context(|| src.display().to_string())?;
    step(&format!(
        "apt-get source {PACKAGE}={VERSION} (download only)"
    ));
    let spec = format!("{PACKAGE}={VERSION}");
    run_checked(
        apt_get(&["source", "--download-only", &spec]).current_dir(&src),
        "apt-get source",
        None,
    )?;
    if !dsc.is_file() {
        bail!("apt-get source left no {}", dsc.display());
    }
    Ok(dsc)
}

/// An exclusive build lock `<root>/build.lock` holding the owner's pid; a lock whose process
/// is gone is stale and taken over. Released on drop.
struct BuildLock(PathBuf);

impl BuildLock {
    fn acquire(root: &Path) -> Result<Self> {
        let path = root.join("build.lock");
        let mut waited = false;
        loop {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    use std::io::Write;
                    let _ = write!(f, "{}", std::process::id());
                    return Ok(Self(path));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let pid = std::fs::read_to_string(&path).unwrap_or_default();
                    let alive = !pid.trim().is_empty()
                        && Path::new(&format!("/proc/{}", pid.trim())).exists();
                    if !alive {
                        let _ = std::fs::remove_file(&path);
                        continue;
                    }
                    if !waited {
                        step(&format!(
                            "waiting for the build of process {} ({})",
                            pid.trim(),
                            path.display()
                        ));
                        waited = true;
                    }
                    std::thread::sleep(std::time::Duration::from_secs(5));
                }
                Err(e) => return Err(e).with_context(|| path.display().to_string()),
            }
        }
    }
}

impl Drop for BuildLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Build (or find) the patched LAMMPS and register it. Concurrent calls on one cache root
/// wait for each other (`build.lock`); the second finds the first's build.
pub fn build(opts: &BuildOptions) -> Result<BuiltEngine> {
    check_tools()?;
    let root = &opts.cache_root;
    std::fs::create_dir_all(root).with_context(|| root.display().to_string())?;
    let _lock = BuildLock::acquire(root)?;
    let patch_files = list_patches(&opts.patches_dir)?;
    let mut patches = Vec::new();
    for p in &patch_files {
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        patches.push((
            name,
            std::fs::read(p).with_context(|| p.display().to_string())?,
        ));
    }
    step("[1/5] Debian source package");
    let dsc = fetch_source(root)?;
    let dsc_bytes = std::fs::read(&dsc).with_context(|| dsc.display().to_string())?;
    let key = build_key(&dsc_bytes, &patches);
    let bdir = root.join(format!("lammps-{key}"));
    let info_path = bdir.join("build-info.json");
    if !opts.force {
        if let Some(mut b) = read_info(&info_path)? {
            if b.binary.is_file() {
                b.reused = true;
                step(&format!(
                    "unchanged source and patches (key {key}): {} ",
                    b.binary.display()
                ));
                register(root, &b)?;
                return Ok(b);
            }
        }
    }
    let src_ok = bdir.join("src.ok");
    let srcdir = bdir.join("src");
    if opts.force || !src_ok.is_file() {
        if bdir.exists() {
            std::fs::remove_dir_all(&bdir).with_context(|| bdir.display().to_string())?;
        }
        std::fs::create_dir_all(&bdir).with_context(|| bdir.display().to_string())?;
        step("[2/5] dpkg-source -x (Debian's quilt series)");
        let tmp = bdir.join("src.unpack");
        run_checked(
            crate::spawn::command("dpkg-source")
                .arg("-x")
                .arg(&dsc)
                .arg(&tmp),
            "dpkg-source -x",
            Some(&bdir.join("unpack.log")),
        )?;
        step(&format!("[3/5] applying {} patches", patch_files.len()));
        for p in &patch_files {
            run_checked(
                crate::spawn::command("patch")
                    .args(["-p1", "--batch", "--forward", "-i"])
                    .arg(p)
                    .current_dir(&tmp),
                &format!("patch -p1 < {}", p.display()),
                None,
            )?;
        }
        std::fs::rename(&tmp, &srcdir).with_context(|| srcdir.display().to_string())?;
        std::fs::write(&src_ok, key.as_bytes()).with_context(|| src_ok.display().to_string())?;
    }
    let _ = SOURCE_DIR;
    let build = bdir.join("build");
    std::fs::create_dir_all(&build).with_context(|| build.display().to_string())?;
    let t0 = Instant::now();
    step("[4/5] cmake configure (serial, GRANULAR + RIGID)");
    run_checked(
        crate::spawn::command("nice")
            .args(["-n", "19", "cmake"])
            .arg(srcdir.join("cmake"))
            .args(CMAKE_OPTIONS)
            .current_dir(&build),
        "cmake configure",
        Some(&bdir.join("cmake.log")),
    )?;
    step(&format!(
        "[5/5] compiling with nice -n 19, -j{} (log {})",
        opts.jobs,
        bdir.join("make.log").display()
    ));
    compile(&build, opts.jobs, &bdir.join("make.log"), opts.progress)?;
    let binary = build.join(BINARY);
    if !binary.is_file() {
        bail!("the build finished without {}", binary.display());
    }
    let b = BuiltEngine {
        binary,
        key,
        build_dir: bdir.clone(),
        debian_version: VERSION.into(),
        patches: patches.iter().map(|p| p.0.clone()).collect(),
        build_seconds: t0.elapsed().as_secs_f64(),
        reused: false,
    };
    write_json_atomic(&info_path, &b)?;
    register(root, &b)?;
    prune_other_builds(root, &bdir);
    step(&format!(
        "built {} in {:.0} s",
        b.binary.display(),
        b.build_seconds
    ));
    Ok(b)
}

/// `cmake --build` with `nice -n 19`, logging to `log`; progress from make's `[ NN%]` lines.
fn compile(build: &Path, jobs: u32, log: &Path, progress: bool) -> Result<()> {
    use std::io::Write;
    let mut child = crate::spawn::command("nice")
        .args(["-n", "19", "cmake", "--build", "."])
        .arg(format!("-j{jobs}"))
        .current_dir(build)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .context("cannot start cmake --build")?;
    let stderr = child.stderr.take();
    let err_thread = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(mut e) = stderr {
            let _ = std::io::Read::read_to_string(&mut e, &mut s);
        }
        s
    });
    let mut logf = std::fs::File::create(log).with_context(|| log.display().to_string())?;
    let bar = if progress {
        let b = indicatif::ProgressBar::new(100);
        b.set_style(
            indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}% {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let mut last_tenth = 0;
    if let Some(out) = child.stdout.take() {
        for line in BufReader::new(out).lines() {
            let line = line.unwrap_or_default();
            let _ = writeln!(logf, "{line}");
            if let Some(pct) = make_percent(&line) {
                match &bar {
                    Some(b) => b.set_position(pct as u64),
                    None if pct / 10 > last_tenth => {
                        last_tenth = pct / 10;
                        step(&format!("compiled {pct}%"));
                    }
                    None => {}
                }
            }
        }
    }
    let status = child.wait().context("waiting for cmake --build")?;
    let err = err_thread.join().unwrap_or_default();
    let _ = logf.write_all(err.as_bytes());
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if !status.success() {
        let tail: Vec<&str> = err.lines().rev().take(20).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        bail!(
            "compiling LAMMPS failed ({status}), log {}:\n{}",
            log.display(),
            tail.join("\n")
        );
    }
    Ok(())
}

/// Remove the build directories of other keys (older source or patches), about 400 MB each.
fn prune_other_builds(root: &Path, keep: &Path) {
    let Ok(rd) = std::fs::read_dir(root) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        let is_build = p
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with("lammps-"));
        if is_build && p.is_dir() && p != keep {
            step(&format!("removing the outdated build {}", p.display()));
            let _ = std::fs::remove_dir_all(&p);
        }
    }
}

/// The percentage of a make progress line `[ 42%] Building ...`.
pub fn make_percent(line: &str) -> Option<u32> {
    let rest = line.trim_start().strip_prefix('[')?;
    let (num, _) = rest.split_once("%]")?;
    num.trim().parse().ok()
}

fn read_info(path: &Path) -> Result<Option<BuiltEngine>> {
    if !path.is_file() {
        return Ok(None);
    }
    let t = std::fs::read_to_string(path).with_context(|| path.display().to_string())?;
    match serde_json::from_str(&t) {
        Ok(b) => Ok(Some(b)),
        Err(_) => Ok(None),
    }
}

fn write_json_atomic<T: Serialize>(path: &Path, v: &T) -> Result<()> {
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, serde_json::to_string_pretty(v)?)
        .with_context(|| tmp.display().to_string())?;
    std::fs::rename(&tmp, path).with_context(|| path.display().to_string())?;
    Ok(())
}

fn register(root: &Path, b: &BuiltEngine) -> Result<()> {
    write_json_atomic(&root.join(REGISTRY_FILE), b)
}

/// The registered patched build of the cache root, if any (and its binary exists).
pub fn registered_in(root: &Path) -> Result<Option<BuiltEngine>> {
    Ok(read_info(&root.join(REGISTRY_FILE))?.filter(|b| b.binary.is_file()))
}

/// The registered patched build of the default cache root.
pub fn registered() -> Result<Option<BuiltEngine>> {
    registered_in(&default_cache_root())
}

/// Resolve a LAMMPS binary name from `[engines] lammps` or `SHAKER_LMP`: `patched` is the
/// registered patched build (error if none: run `shaker engine build --patched`); anything else
/// is returned as given (a path or a name looked up on PATH by the caller).
pub fn resolve_lammps_binary(name: &str) -> Result<PathBuf> {
    if name == "patched" {
        return match registered()? {
            Some(b) => Ok(b.binary),
            None => bail!(
                "no patched LAMMPS is registered in {}: run `shaker engine build --patched`",
                default_cache_root().display()
            ),
        };
    }
    Ok(PathBuf::from(name))
}

/// Whether `binary` is a patched build made by [`build`] (its build directory holds a
/// `build-info.json` naming it). Deck generators use this to drop the stock-LAMMPS wall
/// workaround: on a patched binary the wall takes E itself, not E / (1 + nu) (PITFALLS item 1),
/// and the wall friction torque acts at R - delta/2.
pub fn is_patched(binary: &Path) -> bool {
    let Ok(bin) = binary.canonicalize() else {
        return false;
    };
    let Some(bdir) = bin.parent().and_then(Path::parent) else {
        return false;
    };
    matches!(
        read_info(&bdir.join("build-info.json")),
        Ok(Some(b)) if b.binary.canonicalize().is_ok_and(|p| p == bin)
    )
}
