//! Finding where a key stands in the TOML source (and which key stands at a place), for
//! located error messages.

use toml_edit::{ImDocument, Item};

/// Byte span of the key at `path` (e.g. `["system", "grains", "diameter"]`) in `src`: the key
/// itself when present, else the nearest enclosing key that is present. `None` when none is.
pub fn key_span(src: &str, path: &[&str]) -> Option<std::ops::Range<usize>> {
    let doc = ImDocument::parse(src.to_string()).ok()?;
    let mut item: &Item = doc.as_item();
    let mut best = None;
    for part in path {
        let Some(table) = item.as_table_like() else {
            return best;
        };
        let Some((key, value)) = table.get_key_value(part) else {
            return best;
        };
        best = key.span().or_else(|| value.span()).or(best);
        item = value;
    }
    best
}

/// Dotted path of the deepest key whose key or value span contains `offset`.
pub fn path_at(src: &str, offset: usize) -> Option<String> {
    let doc = ImDocument::parse(src.to_string()).ok()?;
    let mut path: Vec<String> = Vec::new();
    let mut item: &Item = doc.as_item();
    while let Some(table) = item.as_table_like() {
        let next = table.iter().find(|(name, value)| {
            let (key, _) = table.get_key_value(name).expect("key listed by iter");
            let in_key = key.span().is_some_and(|s| s.contains(&offset));
            let in_value = value
                .span()
                .is_some_and(|s| s.start <= offset && offset <= s.end);
            in_key || in_value || (value.is_table() && table_contains(value, offset))
        });
        let Some((name, value)) = next else { break };
        path.push(name.to_string());
        item = value;
    }
    (!path.is_empty()).then(|| path.join("."))
}

/// Whether any key or value inside a (non-inline) table spans `offset`.
fn table_contains(item: &Item, offset: usize) -> bool {
    let Some(t) = item.as_table_like() else {
        return false;
    };
    t.iter().any(|(name, v)| {
        let (k, _) = t.get_key_value(name).expect("key listed by iter");
        k.span().is_some_and(|s| s.start <= offset)
            && (v.span().is_some_and(|s| offset <= s.end) || table_contains(v, offset))
    })
}
