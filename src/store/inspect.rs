//! `shaker inspect`: a listing of groups, datasets (shape, type) and attributes.

use super::attrs::{read_attr_f64, read_attr_str};
use super::{Ctx, Result};
use hdf5::types::TypeDescriptor;
use hdf5::Location;
use std::fmt::Write;
use std::path::Path;

fn attr_lines(loc: &Location, indent: &str, out: &mut String) -> hdf5::Result<()> {
    let mut names = loc.attr_names()?;
    names.sort();
    for n in names {
        let a = loc.attr(&n)?;
        let value = match a.dtype()?.to_descriptor()? {
            TypeDescriptor::VarLenUnicode
            | TypeDescriptor::VarLenAscii
            | TypeDescriptor::FixedAscii(_)
            | TypeDescriptor::FixedUnicode(_) => {
                format!("{:?}", read_attr_str(loc, &n)?.unwrap_or_default())
            }
            TypeDescriptor::Integer(_) if a.size() == 1 => format!("{}", a.read_raw::<i64>()?[0]),
            TypeDescriptor::Unsigned(_) if a.size() == 1 => format!("{}", a.read_raw::<u64>()?[0]),
            TypeDescriptor::Float(_) if a.size() == 1 => {
                format!("{}", read_attr_f64(loc, &n)?.unwrap_or(f64::NAN))
            }
            other => format!("<{other:?} {:?}>", a.shape()),
        };
        let _ = writeln!(out, "{indent}@{n} = {value}");
    }
    Ok(())
}

fn walk(g: &hdf5::Group, path: &str, depth: usize, out: &mut String) -> hdf5::Result<()> {
    let indent = "  ".repeat(depth);
    let mut names = g.member_names()?;
    names.sort();
    for n in names {
        let child = if path == "/" {
            format!("/{n}")
        } else {
            format!("{path}/{n}")
        };
        if let Ok(sub) = g.group(&n) {
            let _ = writeln!(out, "{indent}{child}/");
            attr_lines(&sub, &format!("{indent}  "), out)?;
            walk(&sub, &child, depth + 1, out)?;
        } else if let Ok(ds) = g.dataset(&n) {
            let ty = ds
                .dtype()?
                .to_descriptor()
                .map(|d| format!("{d}"))
                .unwrap_or_else(|_| "?".into());
            let _ = writeln!(out, "{indent}{child}  {ty}{:?}", ds.shape());
            attr_lines(&ds, &format!("{indent}  "), out)?;
        }
    }
    Ok(())
}

/// Text listing of an HDF5 file.
pub fn inspect(path: &Path) -> Result<String> {
    if !path.is_file() {
        return Err(super::StoreError::Layout(
            "no such file".into(),
            path.display().to_string(),
        ));
    }
    let file = hdf5::File::open(path).ctx(path, || "open".into())?;
    let mut out = String::new();
    let _ = writeln!(out, "{}", path.display());
    attr_lines(&file, "  ", &mut out).ctx(path, || "root attributes".into())?;
    walk(&file, "/", 0, &mut out).ctx(path, || "listing".into())?;
    Ok(out)
}
