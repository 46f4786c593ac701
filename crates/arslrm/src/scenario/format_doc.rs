//! `docs/scenario-format.md` against the code. Every key serde reads, in
//! every table, has a row under that table's heading. Its default cell says
//! what happens when a file leaves the key out: `required` when the file is
//! then refused, `none` when the resolved scenario writes nothing, or a TOML
//! value that equals the one the resolved scenario writes. The page has no
//! row for a key the code lacks, and its example file loads.

use std::collections::BTreeMap;

use serde::de::{self, DeserializeOwned, Visitor};

use super::raw::{RawObstacle, RawRect, RawScenario};
use super::{Goal, Scenario, Start};
use crate::params::{
    AeroConfig, ControllerConfig, DrivetrainParams, EnsembleConfig, FrameConfig, ObjectiveConfig,
    PlannerConfig, SimConfig, UncertaintyConfig, VehicleParams,
};
use crate::scene::Limits;

/// Every required key and no optional table; one polygon and one rectangle.
const FILE: &str = r#"name = "doc"
safety_margin = 0.2
[limits]
x = [-5.0, 5.0]
z = [0.0, 6.0]
[[obstacles]]
name = "block"
polygon = [[3.5, 0.0], [4.5, 0.0], [4.5, 1.0], [3.5, 1.0]]
[[obstacles]]
name = "deck"
rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }
[start]
q1 = -3.0
q3 = 2.0
q7 = 1.5707963267948966
[goal]
point = [2.0, 4.5]
tolerance = 0.05
"#;

/// The tables with a heading of their own and a `Default` in `crate::params`.
#[rustfmt::skip]
const OPTIONAL: [&str; 9] = ["vehicle", "aero", "controller", "sim", "planner", "objective", "ensemble", "uncertainty", "frame"];

/// Records the field names a derived `Deserialize` passes to `deserialize_struct`.
struct Probe<'a>(&'a mut Vec<String>);

impl<'de> de::Deserializer<'de> for Probe<'_> {
    type Error = de::value::Error;
    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
        Err(de::Error::custom("not a struct"))
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        fields: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Self::Error> {
        self.0.extend(fields.iter().map(|f| f.to_string()));
        Err(de::Error::custom("probed"))
    }
    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
        byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map
        enum identifier ignored_any
    }
}

/// The keys of a table read as `T`.
fn keys<T: DeserializeOwned>() -> Vec<String> {
    let mut v = Vec::new();
    let _ = T::deserialize(Probe(&mut v));
    assert!(!v.is_empty(), "{} is no struct", std::any::type_name::<T>());
    v
}

/// Section (`""` for the top level) → the keys the code reads there.
fn code_keys() -> BTreeMap<&'static str, Vec<String>> {
    let top = keys::<RawScenario>();
    assert!(OPTIONAL.iter().all(|t| top.iter().any(|k| k == t)));
    let mut obstacle = keys::<RawObstacle>();
    obstacle.extend(keys::<RawRect>().iter().map(|k| format!("rect.{k}")));
    BTreeMap::from([
        (
            "",
            top.into_iter()
                .filter(|k| !OPTIONAL.contains(&k.as_str()))
                .collect(),
        ),
        ("limits", keys::<Limits>()),
        ("obstacles", obstacle),
        ("start", keys::<Start>()),
        ("goal", keys::<Goal>()),
        (
            "vehicle",
            keys::<VehicleParams>()
                .into_iter()
                .filter(|k| k != "drivetrain")
                .collect(),
        ),
        ("vehicle.drivetrain", keys::<DrivetrainParams>()),
        ("aero", keys::<AeroConfig>()),
        ("controller", keys::<ControllerConfig>()),
        ("sim", keys::<SimConfig>()),
        ("planner", keys::<PlannerConfig>()),
        ("objective", keys::<ObjectiveConfig>()),
        ("ensemble", keys::<EnsembleConfig>()),
        ("uncertainty", keys::<UncertaintyConfig>()),
        ("frame", keys::<FrameConfig>()),
    ])
}

/// Section → key → default cell, from the page: `## Top level` and the
/// headings naming a table (`` ## `[vehicle]` ... ``), rows `` | `key` | ``.
fn doc_rows(doc: &str) -> BTreeMap<String, BTreeMap<String, String>> {
    let mut rows: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    let mut section = None;
    for line in doc.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            section = match h.split_once("`[") {
                _ if h == "Top level" => Some(String::new()),
                Some((_, rest)) => Some(rest.split(']').next().unwrap().replace('[', "")),
                None => None,
            };
            continue;
        }
        let (Some(s), true) = (&section, line.starts_with("| `")) else {
            continue;
        };
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        assert!(
            cells.len() >= 5 && cells.iter().all(|c| !c.is_empty()),
            "{line}"
        );
        let (key, default) = (cells[0].trim_matches('`'), cells[2].replace('`', ""));
        let old = rows
            .entry(s.clone())
            .or_default()
            .insert(key.into(), default);
        assert!(old.is_none(), "[{s}] documents `{key}` twice");
    }
    rows
}

/// Removes the key at `path` from every table along it (through arrays of tables).
fn remove(t: &mut toml::Table, path: &[&str]) {
    match (path, path.first().and_then(|k| t.get_mut(*k))) {
        ([key], _) => drop(t.remove(*key)),
        ([_, rest @ ..], Some(toml::Value::Table(sub))) => remove(sub, rest),
        ([_, rest @ ..], Some(toml::Value::Array(items))) => {
            for sub in items.iter_mut().filter_map(|i| i.as_table_mut()) {
                remove(sub, rest);
            }
        }
        _ => {}
    }
}

/// What the code does without the key at `path`: `None` refuses the file,
/// `Some(value)` is what the resolved scenario writes there (if anything).
fn without(path: &[&str]) -> Option<Option<toml::Value>> {
    let mut file: toml::Table = toml::from_str(FILE).unwrap();
    remove(&mut file, path);
    let text = toml::to_string(&file).unwrap();
    let resolved = Scenario::from_toml_str(&text, "t").ok()?.to_toml_string();
    let mut value = Some(toml::Value::Table(toml::from_str(&resolved).unwrap()));
    for key in path {
        value = match value {
            Some(toml::Value::Array(a)) => a.first().and_then(|v| v.get(*key)).cloned(),
            v => v.and_then(|v| v.get(*key).cloned()),
        };
    }
    Some(value)
}

#[test]
fn the_format_page_documents_every_key_and_its_default() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scenario-format.md");
    let doc = std::fs::read_to_string(path).unwrap();
    let rows = doc_rows(&doc);
    let code = code_keys();
    for (section, keys) in &code {
        let documented = rows
            .get(*section)
            .unwrap_or_else(|| panic!("no heading for [{section}]"));
        for key in keys {
            let name = match *section {
                "" => key.clone(),
                s => format!("{s}.{key}"),
            };
            let cell = documented
                .get(key)
                .unwrap_or_else(|| panic!("no row for `{key}` under [{section}]"));
            let path: Vec<&str> = name.split('.').collect();
            match without(&path) {
                None => assert!(
                    cell.starts_with("required"),
                    "{name}: is required, doc says {cell}"
                ),
                Some(None) => assert_eq!(cell, "none", "{name}: has no default value"),
                Some(Some(value)) => {
                    let parsed: toml::Table = toml::from_str(&format!("v = {cell}"))
                        .unwrap_or_else(|e| panic!("{name}: default {cell} is not TOML: {e}"));
                    assert_eq!(
                        parsed["v"], value,
                        "{name}: doc says {cell}, code writes {value}"
                    );
                }
            }
        }
        for key in documented.keys() {
            assert!(
                keys.contains(key),
                "documents `{key}` under [{section}], which the code does not read"
            );
        }
    }
    for section in rows.keys() {
        assert!(
            code.contains_key(section.as_str()),
            "documents a table [{section}] the code does not read"
        );
    }
    // The example file loads.
    let example = doc.split("## Example").nth(1).expect("an Example heading");
    let toml = example
        .split("```toml\n")
        .nth(1)
        .and_then(|b| b.split("```").next());
    Scenario::from_toml_str(toml.expect("a ```toml block"), "example").unwrap();
}
