//! Typed attribute helpers. Strings are written as variable-length UTF-8 (as h5py does for
//! `str`); reading accepts variable- and fixed-length ASCII/UTF-8 and numpy byte strings.

use hdf5::types::{FixedAscii, FixedUnicode, TypeDescriptor, VarLenAscii, VarLenUnicode};
use hdf5::Location;

/// Write (or replace) a scalar f64 attribute.
pub fn write_attr_f64(loc: &Location, name: &str, v: f64) -> hdf5::Result<()> {
    if loc.attr(name).is_ok() {
        loc.delete_attr(name)?;
    }
    loc.new_attr::<f64>().create(name)?.write_scalar(&v)
}

/// Write (or replace) a scalar u64 attribute.
pub fn write_attr_u64(loc: &Location, name: &str, v: u64) -> hdf5::Result<()> {
    if loc.attr(name).is_ok() {
        loc.delete_attr(name)?;
    }
    loc.new_attr::<u64>().create(name)?.write_scalar(&v)
}

/// Write (or replace) a scalar string attribute (variable-length UTF-8).
pub fn write_attr_str(loc: &Location, name: &str, v: &str) -> hdf5::Result<()> {
    if loc.attr(name).is_ok() {
        loc.delete_attr(name)?;
    }
    let s: VarLenUnicode = v
        .parse()
        .map_err(|e| hdf5::Error::from(format!("attribute {name}: {e}")))?;
    loc.new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&s)
}

/// Read a numeric scalar attribute as f64 (any integer or float type); `None` when absent.
pub fn read_attr_f64(loc: &Location, name: &str) -> hdf5::Result<Option<f64>> {
    let Ok(a) = loc.attr(name) else {
        return Ok(None);
    };
    let v = match a.dtype()?.to_descriptor()? {
        TypeDescriptor::Integer(_) => a.read_scalar::<i64>()? as f64,
        TypeDescriptor::Unsigned(_) => a.read_scalar::<u64>()? as f64,
        _ => {
            if a.size() == 1 {
                a.read_raw::<f64>()?[0]
            } else {
                a.read_scalar::<f64>()?
            }
        }
    };
    Ok(Some(v))
}

/// Read an integer scalar attribute exactly (seeds use all 64 bits); a float attribute is
/// truncated. `None` when absent.
pub fn read_attr_u64(loc: &Location, name: &str) -> hdf5::Result<Option<u64>> {
    let Ok(a) = loc.attr(name) else {
        return Ok(None);
    };
    let v = match a.dtype()?.to_descriptor()? {
        TypeDescriptor::Unsigned(_) => a.read_scalar::<u64>()?,
        TypeDescriptor::Integer(_) => a.read_scalar::<i64>()? as u64,
        _ => return Ok(read_attr_f64(loc, name)?.map(|v| v as u64)),
    };
    Ok(Some(v))
}

/// Read a string attribute of any HDF5 string type; `None` when absent.
pub fn read_attr_str(loc: &Location, name: &str) -> hdf5::Result<Option<String>> {
    let Ok(a) = loc.attr(name) else {
        return Ok(None);
    };
    let s = match a.dtype()?.to_descriptor()? {
        TypeDescriptor::VarLenUnicode => a.read_scalar::<VarLenUnicode>()?.as_str().to_string(),
        TypeDescriptor::VarLenAscii => a.read_scalar::<VarLenAscii>()?.as_str().to_string(),
        TypeDescriptor::FixedAscii(_) => a.read_scalar::<FixedAscii<1024>>()?.as_str().to_string(),
        TypeDescriptor::FixedUnicode(_) => {
            a.read_scalar::<FixedUnicode<1024>>()?.as_str().to_string()
        }
        other => return Err(format!("attribute {name} is {other:?}, not a string").into()),
    };
    Ok(Some(s))
}
