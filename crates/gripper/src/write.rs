//! Writing results into a gripper file, keeping every other byte.
//!
//! Edits go through `toml_edit`: only the keys a command owns change (a value keeps the
//! whitespace and comment around it), and the rest of the file — comments, layout, key order,
//! other sections — is kept byte for byte. The result is parsed again with
//! [`Gripper::parse`](crate::Gripper::parse) before it is returned, so a command never writes a
//! file it could not read back.
//!
//! **Hand edits.** Each section a command writes carries a `written_hash`: `fnv1a64:` and the
//! 64-bit FNV-1a hash of the section's *values* (not its comments or layout) in a canonical form
//! (the keys sorted, the values as JSON). For `[model]` it covers every key of the section but
//! the hash; for `[controller]` the keys a command writes: `law`, `gain`, `rate_gain`. Before
//! overwriting, the hash of the values now in the file is compared with the stored one; if they
//! differ — the user changed a value since a command (or `init`) last wrote it — or if there is
//! no stored hash, the write is refused with [`Error::HandEdited`] unless `force` is given.
//! Editing a comment or the layout does not count as a change.

use crate::error::{Error, Result};
use crate::model::{ModelSection, StdError, TfText};
use toml_edit::{Array, DocumentMut, InlineTable, Item, Table, Value};

/// The keys of `[controller]` that commands write (and its hash covers).
pub const CONTROLLER_KEYS: [&str; 3] = ["law", "gain", "rate_gain"];

/// 64-bit FNV-1a of `bytes`.
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The hash of `section`'s values in `text` (every key but `written_hash`, or only `keys`).
fn values_hash(text: &str, section: &str, keys: Option<&[&str]>) -> Result<String> {
    let table: toml::Table = toml::from_str(text).map_err(|e| crate::error::from_toml(text, &e))?;
    let mut s = match table.get(section) {
        Some(toml::Value::Table(t)) => t.clone(),
        _ => toml::Table::new(),
    };
    s.remove("written_hash");
    if let Some(keys) = keys {
        s.retain(|k, _| keys.contains(&k));
    }
    // toml::Table is a BTreeMap (sorted keys); serde_json prints each value canonically.
    let canonical = serde_json::to_string(&s).unwrap_or_default();
    Ok(format!("fnv1a64:{:016x}", fnv1a64(canonical.as_bytes())))
}

fn keys_of(section: &str) -> Option<&'static [&'static str]> {
    (section == "controller").then_some(&CONTROLLER_KEYS[..])
}

/// Refuses to overwrite `section` when its values changed since the last write (or it was never
/// written by a command), unless `force`.
pub fn check_not_hand_edited(text: &str, section: &str, force: bool) -> Result<()> {
    if force {
        return Ok(());
    }
    let actual = values_hash(text, section, keys_of(section))?;
    let doc = parse_mut(text)?;
    let stored = doc
        .get(section)
        .and_then(|t| t.get("written_hash"))
        .and_then(|v| v.as_str())
        .map(str::to_string);
    match stored {
        Some(s) if s == actual => Ok(()),
        stored => Err(Error::HandEdited {
            section: section.to_string(),
            stored: stored.unwrap_or_else(|| "(none)".into()),
            actual,
        }),
    }
}

fn parse_mut(text: &str) -> Result<DocumentMut> {
    text.parse::<DocumentMut>().map_err(|e| {
        let (line, column) = e
            .span()
            .map_or((1, 1), |s| crate::error::line_column(text, s.start));
        Error::Syntax {
            line,
            column,
            message: e.message().trim().to_string(),
        }
    })
}

/// Sets `key` of `table` to `v`, keeping the old value's surrounding whitespace and comment.
/// (`Table::insert` would drop the key's comment; the item is replaced in place instead.)
fn set(table: &mut Table, key: &str, mut v: Value) {
    match table.get_mut(key) {
        Some(item) => {
            if let Some(old) = item.as_value() {
                *v.decor_mut() = old.decor().clone();
            }
            *item = Item::Value(v);
        }
        None => {
            table.insert(key, Item::Value(v));
        }
    }
}

fn section_mut<'a>(doc: &'a mut DocumentMut, name: &str) -> &'a mut Table {
    if !doc.contains_table(name) {
        doc.insert(name, Item::Table(Table::new()));
    }
    doc[name].as_table_mut().expect("checked to be a table")
}

/// Writes the hash of `section`'s values into it, and returns the file.
fn stamp_section(text: &str, section: &str) -> Result<String> {
    let hash = values_hash(text, section, keys_of(section))?;
    let mut doc = parse_mut(text)?;
    let t = section_mut(&mut doc, section);
    if !t.contains_key("written_hash") {
        let mut key = toml_edit::Key::new("written_hash");
        key.leaf_decor_mut().set_prefix(
            "# Written by piezogrip: the hash of this section's values when a command last wrote \
             it (do not edit;\n# a value changed by hand makes the next --write refuse without \
             --force).\n",
        );
        t.insert_formatted(&key, Item::Value(Value::from(hash)));
    } else {
        set(t, "written_hash", Value::from(hash));
    }
    Ok(doc.to_string())
}

/// The file with `written_hash` set in `[model]` and `[controller]` (what `init` writes).
pub fn stamp(text: &str) -> Result<String> {
    let t = stamp_section(text, "model")?;
    stamp_section(&t, "controller")
}

fn tf_value(tf: &TfText) -> Value {
    match tf {
        TfText::Expr(e) => Value::from(e.as_str()),
        TfText::Coefficients { num, den } => {
            let mut t = InlineTable::new();
            t.insert("num", Value::Array(num.iter().copied().collect::<Array>()));
            t.insert("den", Value::Array(den.iter().copied().collect::<Array>()));
            Value::InlineTable(t)
        }
    }
}

/// `text` with `[model]` replaced by `model` (source, plant, rate sensor, standard errors,
/// validity band), everything else kept; refused when `[model]` was edited by hand, unless
/// `force`.
pub fn set_model(text: &str, model: &ModelSection, force: bool) -> Result<String> {
    check_not_hand_edited(text, "model", force)?;
    let mut doc = parse_mut(text)?;
    let t = section_mut(&mut doc, "model");
    set(t, "source", Value::from(model.source.as_str()));
    set(t, "plant", tf_value(&model.plant));
    set(t, "rate_sensor", tf_value(&model.rate_sensor));
    for (k, v) in [
        ("valid_from", model.valid_from),
        ("valid_to", model.valid_to),
    ] {
        match v {
            Some(x) => set(t, k, Value::from(x)),
            None => {
                t.remove(k);
            }
        }
    }
    match &model.standard_errors {
        Some(se) => {
            let mut s = InlineTable::new();
            for (k, v) in se {
                let v = match v {
                    StdError::One(x) => Value::from(*x),
                    StdError::Many(xs) => Value::Array(xs.iter().copied().collect::<Array>()),
                };
                s.insert(k, v);
            }
            set(t, "standard_errors", Value::InlineTable(s));
        }
        None => {
            t.remove("standard_errors");
        }
    }
    let out = stamp_section(&doc.to_string(), "model")?;
    crate::Gripper::parse(&out)?;
    Ok(out)
}

/// `text` with `[controller]`'s law and gains K and ℓ (V/V) replaced (the gains belong to the
/// law they were tuned for), everything else kept; refused when those were edited by hand,
/// unless `force`.
pub fn set_gains(
    text: &str,
    law: crate::controller::LawName,
    gain: f64,
    rate_gain: f64,
    force: bool,
) -> Result<String> {
    check_not_hand_edited(text, "controller", force)?;
    let mut doc = parse_mut(text)?;
    let t = section_mut(&mut doc, "controller");
    set(t, "law", Value::from(law.name()));
    set(t, "gain", Value::from(gain));
    set(t, "rate_gain", Value::from(rate_gain));
    let out = stamp_section(&doc.to_string(), "controller")?;
    crate::Gripper::parse(&out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::LawName::Fig1;
    use crate::{Gripper, TEMPLATE};

    /// Lines of `a` and `b` that differ (by position; both have the same line count here).
    fn changed<'a>(a: &'a str, b: &'a str) -> Vec<(&'a str, &'a str)> {
        a.lines().zip(b.lines()).filter(|(x, y)| x != y).collect()
    }

    #[test]
    fn set_gains_changes_only_the_gains() {
        let init = stamp(TEMPLATE).unwrap();
        let out = set_gains(&init, Fig1, 412.5, 31.25, false).unwrap();
        let g = Gripper::parse(&out).unwrap();
        assert_eq!(g.gains(), (412.5, 31.25));
        // Same line count (the hash existed), and only the three lines differ.
        assert_eq!(init.lines().count(), out.lines().count());
        let d = changed(&init, &out);
        assert_eq!(d.len(), 3, "{d:?}");
        assert!(
            d[0].1 == "gain = 412.5" && d[1].1 == "rate_gain = 31.25",
            "{d:?}"
        );
        assert!(d[2].1.starts_with("written_hash = \"fnv1a64:"), "{d:?}");
        // Everything but those lines is the template byte for byte, comments included.
        let keep = |s: &str| {
            s.lines()
                .filter(|l| {
                    !l.starts_with("gain =")
                        && !l.starts_with("rate_gain =")
                        && !l.starts_with("written_hash =")
                })
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(keep(&out), keep(&init));
        // A second write over the first is accepted (the hash matches).
        set_gains(&out, Fig1, 400.0, 30.0, false).unwrap();
    }

    #[test]
    fn hand_edit_is_refused_without_force() {
        let init = stamp(TEMPLATE).unwrap();
        // A comment edit is not a value edit.
        let commented = init.replace("# Feedforward gain K", "# My note. Feedforward gain K");
        set_gains(&commented, Fig1, 350.0, 20.0, false).unwrap();
        let edited = init.replace("gain = 300.0", "gain = 310.0");
        let e = set_gains(&edited, Fig1, 350.0, 20.0, false).unwrap_err();
        assert!(matches!(&e, Error::HandEdited { section, .. } if section == "controller"));
        assert!(e.to_string().contains("--force"), "{e}");
        set_gains(&edited, Fig1, 350.0, 20.0, true).unwrap();
        // A file never written by a command (no hash) is hand-written.
        assert!(matches!(
            set_gains(TEMPLATE, Fig1, 350.0, 20.0, false),
            Err(Error::HandEdited { .. })
        ));
        // Editing a value the controller hash does not cover (the sample rate) is not refused.
        let other = init.replace("sample_rate = 1000.0", "sample_rate = 2000.0");
        set_gains(&other, Fig1, 350.0, 20.0, false).unwrap();
        // [model]: the whole section is covered.
        let edited = init.replace(
            "source = \"thesis eq. (3) and eq. (4)\"",
            "source = \"mine\"",
        );
        let m = Gripper::parse(TEMPLATE).unwrap().model.section;
        assert!(matches!(
            set_model(&edited, &m, false),
            Err(Error::HandEdited { .. })
        ));
    }

    #[test]
    fn set_model_writes_provenance_and_errors() {
        let init = stamp(TEMPLATE).unwrap();
        let mut m = Gripper::parse(TEMPLATE).unwrap().model.section;
        m.source = "identified from step.csv".into();
        m.plant = TfText::Expr("1200*(s+4)/(s*(s+80)*(s+40)*(s+12))".into());
        m.standard_errors = Some(
            [
                ("plant_gain".to_string(), StdError::One(3.5)),
                (
                    "plant_poles".to_string(),
                    StdError::Many(vec![f64::NAN, 1.5, 0.5]),
                ),
            ]
            .into_iter()
            .collect(),
        );
        m.valid_from = Some(1.0);
        m.valid_to = Some(300.0);
        let out = set_model(&init, &m, false).unwrap();
        let g = Gripper::parse(&out).unwrap();
        assert_eq!(
            g.model.plant,
            piezogrip_lti::parse("1200*(s+4)/(s*(s+80)*(s+40)*(s+12))").unwrap()
        );
        assert_eq!(g.model.section.source, "identified from step.csv");
        assert_eq!(g.model.section.valid_to, Some(300.0));
        // Outside [model] nothing changed.
        let (a, b) = (
            init.find("\n[model]").unwrap(),
            out.find("\n[model]").unwrap(),
        );
        assert_eq!(&init[..a], &out[..b]);
        let (a, b) = (
            init.find("\n[controller]").unwrap(),
            out.find("\n[controller]").unwrap(),
        );
        assert_eq!(&init[a..], &out[b..]);
        // An unstable rate sensor is refused and nothing is returned.
        m.rate_sensor = TfText::Expr("1/(s-1)".into());
        let e = set_model(&out, &m, false).unwrap_err().to_string();
        assert!(e.contains("model.rate_sensor"), "{e}");
    }
}
