//! The deck templates of `lammps_inputs/`: real LAMMPS / LIGGGHTS input text cut into named
//! sections, with named placeholders for typed values.
//!
//! Syntax of a template file:
//! - a line `#: name` starts the section `name`, which runs to the next such line;
//! - the lines before the first section, and lines starting with `##`, are notes for the
//!   reader of the template: they never reach a deck;
//! - `{{name}}` is a placeholder: [`Template::fill`] replaces it with a [`Value`] and refuses
//!   a section with a placeholder left unfilled or a value given but not used.
//!
//! Values are typed: numbers are printed in shortest round-trip form ([`super::num`]),
//! counts as integers, fixed words come from the code (`&'static str`), and the few labels
//! that are not (a point id, a file name in a comment) are checked to be one line of plain
//! characters, so no text can smuggle a command (LAMMPS has `shell`) into a deck.

use anyhow::{anyhow, bail, Result};

/// A typed value of a placeholder.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A real number, printed as [`super::num`] (`{:e}`, shortest round trip).
    Num(f64),
    /// A count or a seed.
    Int(u64),
    /// A fixed word or fragment chosen by the code.
    Word(&'static str),
    /// A label (point id, file name, title): letters, digits, spaces and `._-+=/(),:` only.
    Label(String),
}

impl Value {
    fn render(&self, placeholder: &str) -> Result<String> {
        Ok(match self {
            Value::Num(x) if x.is_finite() => super::num(*x),
            Value::Num(x) => bail!("{{{{{placeholder}}}}}: {x} is not a finite number"),
            Value::Int(n) => n.to_string(),
            Value::Word(w) => (*w).to_string(),
            Value::Label(s) => {
                let ok = |c: char| c.is_ascii_alphanumeric() || " ._-+=/(),:".contains(c);
                if let Some(c) = s.chars().find(|&c| !ok(c)) {
                    bail!("{{{{{placeholder}}}}}: {s:?} has the character {c:?}, which a deck does not take");
                }
                s.clone()
            }
        })
    }
}

/// One template file, cut into its sections.
#[derive(Debug, Clone)]
pub struct Template {
    /// Path under `lammps_inputs/` (for messages).
    pub path: &'static str,
    sections: Vec<(&'static str, String)>,
}

impl Template {
    /// Cut `text` (the file `path`) into its sections.
    pub fn parse(path: &'static str, text: &'static str) -> Self {
        let mut sections: Vec<(&'static str, String)> = vec![];
        for line in text.lines() {
            if let Some(name) = line.strip_prefix("#: ") {
                sections.push((name.trim(), String::new()));
            } else if let Some((_, body)) = sections.last_mut() {
                if !line.starts_with("##") {
                    body.push_str(line);
                    body.push('\n');
                }
            }
        }
        Self { path, sections }
    }

    /// The names of the sections, in file order.
    pub fn section_names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.sections.iter().map(|s| s.0)
    }

    /// The raw text of section `name`.
    pub fn section(&self, name: &str) -> Result<&str> {
        self.sections
            .iter()
            .find(|s| s.0 == name)
            .map(|s| s.1.as_str())
            .ok_or_else(|| anyhow!("lammps_inputs/{}: no section {name:?}", self.path))
    }

    /// Section `name` with every placeholder replaced by its value.
    pub fn fill(&self, name: &str, values: &[(&str, Value)]) -> Result<String> {
        let text = self.section(name)?;
        if let Ok(mut used) = USED.lock() {
            used.insert((self.path, name.to_string()));
        }
        let mut out = String::with_capacity(text.len() + 64);
        let mut used = vec![false; values.len()];
        let mut rest = text;
        while let Some(at) = rest.find("{{") {
            out.push_str(&rest[..at]);
            let after = &rest[at + 2..];
            let end = after.find("}}").ok_or_else(|| {
                anyhow!(
                    "lammps_inputs/{} section {name}: an unclosed {{{{",
                    self.path
                )
            })?;
            let key = &after[..end];
            let k = values.iter().position(|(n, _)| *n == key).ok_or_else(|| {
                anyhow!(
                    "lammps_inputs/{} section {name}: no value for {{{{{key}}}}}",
                    self.path
                )
            })?;
            used[k] = true;
            out.push_str(&values[k].1.render(key)?);
            rest = &after[end + 2..];
        }
        out.push_str(rest);
        if let Some(k) = used.iter().position(|u| !u) {
            bail!(
                "lammps_inputs/{} section {name}: the value {:?} has no placeholder",
                self.path,
                values[k].0
            );
        }
        Ok(out)
    }

    /// Section `name` as it stands (it has no placeholder).
    pub fn text(&self, name: &str) -> Result<String> {
        self.fill(name, &[])
    }
}

/// The (file, section) pairs filled so far in this process: the tests check that every
/// section of `lammps_inputs/` is used by some deck.
static USED: std::sync::Mutex<std::collections::BTreeSet<(&'static str, String)>> =
    std::sync::Mutex::new(std::collections::BTreeSet::new());

/// The sections of [`all`] that no deck of this process has used yet, as `file: section`.
pub fn unused_sections() -> Vec<String> {
    let used = USED.lock().map(|u| u.clone()).unwrap_or_default();
    all()
        .iter()
        .flat_map(|t| t.section_names().map(move |n| (t.path, n)))
        .filter(|(p, n)| !used.contains(&(*p, n.to_string())))
        .map(|(p, n)| format!("{p}: {n}"))
        .collect()
}

/// The placeholders of a section's text, in order of appearance.
pub fn placeholders(text: &str) -> Vec<&str> {
    let mut out = vec![];
    let mut rest = text;
    while let Some(at) = rest.find("{{") {
        let after = &rest[at + 2..];
        let Some(end) = after.find("}}") else { break };
        out.push(&after[..end]);
        rest = &after[end + 2..];
    }
    out
}

/// Every template file of `lammps_inputs/`, as the binary carries them.
pub fn all() -> &'static [Template] {
    macro_rules! t {
        ($p:literal) => {
            Template::parse($p, include_str!(concat!("../../lammps_inputs/", $p)))
        };
    }
    static ALL: std::sync::OnceLock<Vec<Template>> = std::sync::OnceLock::new();
    ALL.get_or_init(|| {
        vec![
            t!("header.lmp"),
            t!("series.lmp"),
            t!("lammps/in.shaker"),
            t!("lammps/in.resume"),
            t!("lammps/runs.lmp"),
            t!("lammps/in.model"),
            t!("lammps/walls.lmp"),
            t!("lammps/blade.lmp"),
            t!("liggghts/in.shaker"),
            t!("liggghts/mesh.lmp"),
        ]
    })
}

/// The template file `path` (one of [`all`]).
pub fn get(path: &str) -> &'static Template {
    all()
        .iter()
        .find(|t| t.path == path)
        .unwrap_or_else(|| panic!("no template lammps_inputs/{path}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fills_and_refuses_what_does_not_fit() {
        let t = Template::parse(
            "t",
            "notes\n#: a\n## a note\nrun {{n}} # {{who}}\nfix g all gravity {{g}}\n#: b\nplain\n",
        );
        let a = t
            .fill(
                "a",
                &[
                    ("n", Value::Int(10)),
                    ("g", Value::Num(9.81)),
                    ("who", Value::Label("gamma-39.8_enabled-true".into())),
                ],
            )
            .unwrap();
        assert_eq!(
            a,
            "run 10 # gamma-39.8_enabled-true\nfix g all gravity 9.81e0\n"
        );
        assert_eq!(t.text("b").unwrap(), "plain\n");
        assert!(t.fill("a", &[("n", Value::Int(1))]).is_err(), "missing");
        let extra = [
            ("n", Value::Int(1)),
            ("g", Value::Num(1.0)),
            ("who", Value::Word("x")),
            ("z", Value::Int(2)),
        ];
        assert!(t.fill("a", &extra).is_err(), "unused value");
        for bad in ["a\nshell rm -rf /", "x $y", "a&", "\"q\""] {
            let v = [
                ("n", Value::Int(1)),
                ("g", Value::Num(1.0)),
                ("who", Value::Label(bad.into())),
            ];
            assert!(t.fill("a", &v).is_err(), "{bad:?} reached a deck");
        }
        let nan = [
            ("n", Value::Int(1)),
            ("g", Value::Num(f64::NAN)),
            ("who", Value::Word("x")),
        ];
        assert!(t.fill("a", &nan).is_err());
        assert!(t.section("c").is_err());
    }

    #[test]
    fn every_template_parses_into_named_sections() {
        for t in all() {
            let names: Vec<_> = t.section_names().collect();
            assert!(!names.is_empty(), "{}: no section", t.path);
            let mut sorted = names.clone();
            sorted.sort();
            sorted.dedup();
            assert_eq!(sorted.len(), names.len(), "{}: a section twice", t.path);
        }
    }
}
