//! Scenario documents as TOML values: key paths, merging (`extends`), overrides, finiteness.

use std::fmt;

use toml::{Table, Value};

use crate::error::{Error, Result};

/// The deepest nesting of tables and arrays a scenario document may have, and the most
/// segments a key path may have. The deepest key of a built-in scenario has five
/// (`team.robots[2].camera.distortion[0]`); the limit leaves room for any scenario a person
/// writes and keeps every recursive walk of a document (merging, setting, converting,
/// dropping) far from the stack's end.
pub const MAX_DEPTH: usize = 32;

/// One step of a key path such as `team.robots[2].mass`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Segment {
    Key(String),
    Index(usize),
    /// `[*]`: every element of an array (in overrides).
    Every,
}

/// A key path: `team.robots[2].mass`, `gains.payload.kp[0]`, `team.robots[*].cable_length`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct KeyPath(pub Vec<Segment>);

impl KeyPath {
    /// Parses a key path; bare keys are `[A-Za-z0-9_-]+`, indices are `[N]` or `[*]`.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = |why: &str| {
            // A key path of thousands of segments is named by its start.
            let shown = match text.char_indices().nth(80) {
                Some((cut, _)) => format!("{}…", &text[..cut]),
                None => text.to_owned(),
            };
            Error::InvalidInput(format!(
                "key path `{shown}` is malformed: {why} (write it like `team.robots[2].mass`)"
            ))
        };
        let mut segments = Vec::new();
        let mut rest = text.trim();
        if rest.is_empty() {
            return Err(bad("it is empty"));
        }
        let mut expect_key = true;
        while !rest.is_empty() {
            if segments.len() >= MAX_DEPTH {
                return Err(bad(&format!(
                    "it has more than {MAX_DEPTH} segments, deeper than any scenario document"
                )));
            }
            if let Some(after) = rest.strip_prefix('[') {
                if expect_key {
                    return Err(bad("an index must follow a key"));
                }
                let end = after.find(']').ok_or_else(|| bad("`[` without `]`"))?;
                let inside = after[..end].trim();
                segments.push(if inside == "*" {
                    Segment::Every
                } else {
                    Segment::Index(inside.parse().map_err(|_| bad("index is not a number"))?)
                });
                rest = &after[end + 1..];
                expect_key = false;
            } else if let Some(after) = rest.strip_prefix('.') {
                if expect_key {
                    return Err(bad("empty key"));
                }
                rest = after;
                expect_key = true;
            } else {
                if !expect_key {
                    return Err(bad("missing `.` between keys"));
                }
                let end = rest.find(['.', '[']).unwrap_or(rest.len());
                let key = &rest[..end];
                if key.is_empty()
                    || !key
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
                {
                    return Err(bad("keys are letters, digits, `_` and `-`"));
                }
                segments.push(Segment::Key(key.to_owned()));
                rest = &rest[end..];
                expect_key = false;
            }
        }
        if expect_key {
            return Err(bad("it ends with `.`"));
        }
        Ok(Self(segments))
    }

    /// The leading segments before the first `[*]`.
    fn concrete_prefix(&self) -> &[Segment] {
        let end = self
            .0
            .iter()
            .position(|s| *s == Segment::Every)
            .unwrap_or(self.0.len());
        &self.0[..end]
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, segment) in self.0.iter().enumerate() {
            match segment {
                Segment::Key(k) if i == 0 => write!(f, "{k}")?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(n) => write!(f, "[{n}]")?,
                Segment::Every => write!(f, "[*]")?,
            }
        }
        Ok(())
    }
}

/// Deep merge of `over` onto `base`: tables merge key by key; arrays and scalars replace.
/// A table whose `kind` differs from the base's (a trajectory of another kind) replaces it whole,
/// since the fields of one kind mean nothing to another.
pub fn merge(base: &mut Table, over: &Table) {
    for (key, value) in over {
        match (base.get_mut(key), value) {
            (Some(Value::Table(b)), Value::Table(o)) if same_kind(b, o) => merge(b, o),
            _ => {
                base.insert(key.clone(), value.clone());
            }
        }
    }
}

fn same_kind(base: &Table, over: &Table) -> bool {
    match (base.get("kind"), over.get("kind")) {
        (Some(b), Some(o)) => b == o,
        _ => true,
    }
}

/// Sets `path` to `value` in `table`, creating missing tables on the way. Indices must exist;
/// `[*]` sets the rest of the path in every element.
pub fn set(table: &mut Table, path: &KeyPath, value: &Value) -> Result<()> {
    let Some(Segment::Key(first)) = path.0.first() else {
        return Err(Error::InvalidInput(format!(
            "key path `{path}` must start with a key"
        )));
    };
    let mut root = Value::Table(std::mem::take(table));
    let result = set_in(&mut root, first, &path.0[1..], value, path);
    if let Value::Table(t) = root {
        *table = t;
    }
    result
}

fn set_in(
    node: &mut Value,
    key: &str,
    rest: &[Segment],
    value: &Value,
    path: &KeyPath,
) -> Result<()> {
    let not_a = |what: &str| {
        Error::InvalidInput(format!(
            "cannot set `{path}`: the value before `{key}` is not {what}"
        ))
    };
    let Value::Table(table) = node else {
        return Err(not_a("a table"));
    };
    let Some((next, tail)) = rest.split_first() else {
        // Changing a table's `kind` starts it afresh, as in `merge`.
        if key == "kind" && table.get("kind").is_some_and(|old| old != value) {
            table.clear();
        }
        table.insert(key.to_owned(), value.clone());
        return Ok(());
    };
    let child = table.entry(key.to_owned()).or_insert_with(|| match next {
        Segment::Key(_) => Value::Table(Table::new()),
        _ => Value::Array(Vec::new()),
    });
    descend(child, next, tail, value, path)
}

fn descend(
    node: &mut Value,
    seg: &Segment,
    rest: &[Segment],
    value: &Value,
    path: &KeyPath,
) -> Result<()> {
    match seg {
        Segment::Key(k) => set_in(node, k, rest, value, path),
        Segment::Index(i) => {
            let Value::Array(items) = node else {
                return Err(Error::InvalidInput(format!(
                    "cannot set `{path}`: index [{i}] applied to something that is not an array"
                )));
            };
            let len = items.len();
            let item = items.get_mut(*i).ok_or_else(|| {
                Error::InvalidInput(format!(
                    "cannot set `{path}`: index [{i}] is out of range (the array has {len} \
                     element(s), numbered from 0)"
                ))
            })?;
            set_item(item, rest, value, path)
        }
        Segment::Every => {
            let Value::Array(items) = node else {
                return Err(Error::InvalidInput(format!(
                    "cannot set `{path}`: [*] applied to something that is not an array"
                )));
            };
            items
                .iter_mut()
                .try_for_each(|item| set_item(item, rest, value, path))
        }
    }
}

fn set_item(item: &mut Value, rest: &[Segment], value: &Value, path: &KeyPath) -> Result<()> {
    match rest.split_first() {
        None => {
            *item = value.clone();
            Ok(())
        }
        Some((next, tail)) => descend(item, next, tail, value, path),
    }
}

/// The value at `path` (no `[*]`), if there is one.
pub fn lookup<'a>(table: &'a Table, path: &KeyPath) -> Option<&'a Value> {
    if path.0.contains(&Segment::Every) || depth_present(table, path) < path.0.len() {
        return None;
    }
    let mut node: Option<&Value> = None;
    for seg in &path.0 {
        node = match (node, seg) {
            (None, Segment::Key(k)) => table.get(k),
            (Some(Value::Table(t)), Segment::Key(k)) => t.get(k),
            (Some(Value::Array(a)), Segment::Index(i)) => a.get(*i),
            _ => None,
        };
    }
    node
}

/// Whether an override of `overridden` set what `key` names or a table that holds it:
/// `overridden` is a prefix of `key`, `[*]` matching any index.
pub fn overlaps(overridden: &KeyPath, key: &KeyPath) -> bool {
    overridden.0.len() <= key.0.len()
        && overridden.0.iter().zip(&key.0).all(|(a, b)| {
            a == b
                || matches!(
                    (a, b),
                    (Segment::Every, Segment::Index(_)) | (Segment::Index(_), Segment::Every)
                )
        })
}

/// How many leading segments of `path` exist in `table` (used to say which file a key is from).
pub fn depth_present(table: &Table, path: &KeyPath) -> usize {
    let segments = path.concrete_prefix();
    let mut node = None::<&Value>;
    for (depth, seg) in segments.iter().enumerate() {
        let next = match (node, seg) {
            (None, Segment::Key(k)) => table.get(k),
            (Some(Value::Table(t)), Segment::Key(k)) => t.get(k),
            (Some(Value::Array(a)), Segment::Index(i)) => a.get(*i),
            _ => None,
        };
        match next {
            Some(v) => node = Some(v),
            None => return depth,
        }
    }
    segments.len()
}

/// How deeply tables and arrays nest in `value` (a number, string or boolean is depth 0),
/// counted without recursion.
#[must_use]
pub fn depth(value: &Value) -> usize {
    let mut deepest = 0;
    let mut stack = vec![(value, 0usize)];
    while let Some((node, d)) = stack.pop() {
        let children: Box<dyn Iterator<Item = &Value>> = match node {
            Value::Table(t) => Box::new(t.values()),
            Value::Array(a) => Box::new(a.iter()),
            _ => continue,
        };
        deepest = deepest.max(d + 1);
        stack.extend(children.map(|c| (c, d + 1)));
    }
    deepest
}

/// How deeply tables and arrays nest in `table`, itself included.
#[must_use]
pub fn table_depth(table: &Table) -> usize {
    1 + table.values().map(depth).max().unwrap_or(0)
}

/// Refuses a nesting `levels` deep (a value's [`depth`] plus the segments of the key path it
/// is set at) beyond [`MAX_DEPTH`], naming `origin` and `key`.
pub fn check_depth(levels: usize, origin: &str, key: &str) -> Result<()> {
    if levels > MAX_DEPTH {
        return Err(Error::Config {
            origin: origin.to_owned(),
            key: key.to_owned(),
            message: format!(
                "tables and arrays nest {levels} levels deep; a scenario nests at most \
                 {MAX_DEPTH}"
            ),
        });
    }
    Ok(())
}

/// Refuses NaN and infinite numbers anywhere in the document, naming the key.
pub fn check_finite(value: &Value, origin: &str) -> Result<()> {
    fn walk(value: &Value, path: &mut Vec<Segment>, origin: &str) -> Result<()> {
        match value {
            Value::Float(f) if !f.is_finite() => Err(Error::Config {
                origin: origin.to_owned(),
                key: KeyPath(path.clone()).to_string(),
                message: format!("must be a finite number, got {f}"),
            }),
            Value::Table(t) => t.iter().try_for_each(|(k, v)| {
                path.push(Segment::Key(k.clone()));
                let r = walk(v, path, origin);
                path.pop();
                r
            }),
            Value::Array(a) => a.iter().enumerate().try_for_each(|(i, v)| {
                path.push(Segment::Index(i));
                let r = walk(v, path, origin);
                path.pop();
                r
            }),
            _ => Ok(()),
        }
    }
    walk(value, &mut Vec::new(), origin)
}

/// A value written on a command line: TOML (`0.3`, `[1, 2, 3]`, `true`, `"text"`), or else a
/// bare word taken as a string (`lissajous`).
pub fn parse_value(text: &str) -> Value {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Wrapper {
        v: Value,
    }
    toml::from_str::<Wrapper>(&format!("v = {text}"))
        .map(|w| w.v)
        .unwrap_or_else(|_| Value::String(text.trim().to_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Table {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn key_paths_round_trip() {
        for text in [
            "a",
            "team.robots[2].mass",
            "gains.payload.kp[0]",
            "team.robots[*].x",
        ] {
            assert_eq!(KeyPath::parse(text).unwrap().to_string(), text);
        }
        for bad in [
            "", "a.", ".a", "a..b", "a[1", "a[x]", "a b", "a[0]b", "a.[0]", "[0]",
        ] {
            assert!(KeyPath::parse(bad).is_err(), "{bad:?} should be refused");
        }
    }

    #[test]
    fn merge_replaces_arrays_and_tables_of_another_kind() {
        let mut base = table("x = 1\n[t]\nkind = 'a'\np = 1\n[u]\nq = 1\nr = [1, 2]");
        merge(&mut base, &table("[t]\nkind = 'b'\ns = 2\n[u]\nr = [3]"));
        assert_eq!(
            base,
            table("x = 1\n[t]\nkind = 'b'\ns = 2\n[u]\nq = 1\nr = [3]")
        );
        merge(&mut base, &table("[t]\ns = 5"));
        assert_eq!(base["t"], table("kind = 'b'\ns = 5").into());
    }

    #[test]
    fn set_creates_tables_and_checks_indices() {
        let mut t = table("[[r]]\nm = 1\n[[r]]\nm = 2");
        set(
            &mut t,
            &KeyPath::parse("r[1].m").unwrap(),
            &Value::Integer(7),
        )
        .unwrap();
        set(
            &mut t,
            &KeyPath::parse("a.b.c").unwrap(),
            &Value::Boolean(true),
        )
        .unwrap();
        set(
            &mut t,
            &KeyPath::parse("r[*].l").unwrap(),
            &Value::Float(0.5),
        )
        .unwrap();
        assert_eq!(
            t,
            table("a.b.c = true\n[[r]]\nm = 1\nl = 0.5\n[[r]]\nm = 7\nl = 0.5")
        );
        let err = set(
            &mut t,
            &KeyPath::parse("r[5].m").unwrap(),
            &Value::Integer(1),
        );
        assert!(err.unwrap_err().to_string().contains("out of range"));
    }

    #[test]
    fn setting_another_kind_clears_the_table() {
        let mut t = table("[t]\nkind = 'a'\np = 1");
        set(
            &mut t,
            &KeyPath::parse("t.kind").unwrap(),
            &Value::from("a"),
        )
        .unwrap();
        assert_eq!(t, table("[t]\nkind = 'a'\np = 1"));
        set(
            &mut t,
            &KeyPath::parse("t.kind").unwrap(),
            &Value::from("b"),
        )
        .unwrap();
        assert_eq!(t, table("[t]\nkind = 'b'"));
    }

    #[test]
    fn overlapping_paths() {
        let p = |s: &str| KeyPath::parse(s).unwrap();
        assert!(overlaps(
            &p("team.robots[*].mass"),
            &p("team.robots[2].mass")
        ));
        assert!(overlaps(&p("team.robots[2]"), &p("team.robots[2].mass")));
        assert!(!overlaps(
            &p("team.robots[2].camera.rate"),
            &p("team.robots[2].camera")
        ));
        assert!(!overlaps(&p("team.robots[0].mass"), &p("team.robots")));
        assert!(!overlaps(
            &p("team.robots[1].mass"),
            &p("team.robots[2].mass")
        ));
        assert!(!overlaps(&p("payload.mass"), &p("payload.inertia")));
    }

    #[test]
    fn depth_present_counts_existing_segments() {
        let t = table("[[team.robots]]\nmass = 1.0");
        let depth = |p: &str| depth_present(&t, &KeyPath::parse(p).unwrap());
        assert_eq!(depth("team.robots[0].mass"), 4);
        assert_eq!(depth("team.robots[1].mass"), 2);
        assert_eq!(depth("payload.mass"), 0);
        assert_eq!(depth("team.robots[*].mass"), 2);
    }

    #[test]
    fn non_finite_numbers_are_named() {
        let t = Value::Table(table("[a]\nb = [1.0, nan]"));
        let err = check_finite(&t, "f.toml").unwrap_err().to_string();
        assert_eq!(err, "f.toml: a.b[1]: must be a finite number, got NaN");
    }

    #[test]
    fn command_line_values() {
        assert_eq!(parse_value("0.3"), Value::Float(0.3));
        assert_eq!(parse_value("3"), Value::Integer(3));
        assert_eq!(parse_value("lissajous"), Value::String("lissajous".into()));
        assert_eq!(
            parse_value("[1, 2]"),
            Value::Array(vec![1.into(), 2.into()])
        );
    }
}
