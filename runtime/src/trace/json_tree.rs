//! Dotted column names (`gait.x`, `desired.KickBall`) as nested JSON objects, so tools address
//! them naturally: Foxglove as `/behavior/<layer>.gait.x`, PlotJuggler as `gait/x`.
//!
//! Guarantees: [`build`] accepts a set of names only if no name is also a prefix of another
//! (`gait` and `gait.x` cannot both be leaves) and no segment is empty; members keep the order of
//! their first column, so the same columns always give the same bytes.

use serde_json::{Map, Value, json};

use super::schema::ColumnKind;

/// One member of a JSON object: its key and either a column or an object of further members.
#[derive(Debug, PartialEq)]
pub(super) struct Member {
    key: String,
    /// `key` as a JSON string, escaped once here rather than in every message.
    json_key: String,
    node: Node,
}

#[derive(Debug, PartialEq)]
enum Node {
    Leaf(usize),
    Object(Vec<Member>),
}

impl Member {
    fn new(key: &str, node: Node) -> Self {
        Self { key: key.to_owned(), json_key: Value::String(key.to_owned()).to_string(), node }
    }
}

/// The members of the message object for columns named `names` (in column order).
pub(super) fn build<'a>(names: impl IntoIterator<Item = &'a str>) -> Result<Vec<Member>, String> {
    let mut root = Vec::new();
    for (column, name) in names.into_iter().enumerate() {
        let segments: Vec<&str> = name.split('.').collect();
        if segments.iter().any(|s| s.is_empty()) {
            return Err(format!("column name `{name}` has an empty `.` segment"));
        }
        insert(&mut root, &segments, column, name)?;
    }
    Ok(root)
}

fn insert(members: &mut Vec<Member>, segments: &[&str], column: usize, name: &str) -> Result<(), String> {
    let (first, rest) = match segments {
        [first, rest @ ..] => (*first, rest),
        [] => return Ok(()),
    };
    let conflict =
        || format!("column name `{name}` collides with another column (one is a prefix of the other, or repeats it)");
    match members.iter_mut().find(|m| m.key == first) {
        None if rest.is_empty() => members.push(Member::new(first, Node::Leaf(column))),
        None => {
            let mut inner = Vec::new();
            insert(&mut inner, rest, column, name)?;
            members.push(Member::new(first, Node::Object(inner)));
        }
        Some(Member { node: Node::Object(inner), .. }) if !rest.is_empty() => insert(inner, rest, column, name)?,
        Some(_) => return Err(conflict()),
    }
    Ok(())
}

/// Appends `,"key":value` for each member (values from `row`; non-finite as `null`).
pub(super) fn write_members(members: &[Member], row: &[f64], out: &mut String) {
    for m in members {
        out.push(',');
        out.push_str(&m.json_key);
        out.push(':');
        match &m.node {
            Node::Leaf(c) => {
                let v = row[*c];
                if v.is_finite() {
                    super::format_value(out, v);
                } else {
                    out.push_str("null");
                }
            }
            Node::Object(inner) => {
                out.push('{');
                let start = out.len();
                write_members(inner, row, out);
                // The first member wrote a leading comma inside the braces: drop it.
                if out.as_bytes().get(start) == Some(&b',') {
                    out.remove(start);
                }
                out.push('}');
            }
        }
    }
}

/// JSON Schema `properties` for `members`, each leaf described by its column kind.
pub(super) fn schema_properties(members: &[Member], kinds: &[ColumnKind]) -> Map<String, Value> {
    members
        .iter()
        .map(|m| {
            let schema = match &m.node {
                Node::Leaf(c) => {
                    json!({"type": ["number", "null"], "description": kinds[*c].as_str()})
                }
                Node::Object(inner) => {
                    json!({"type": "object", "properties": schema_properties(inner, kinds)})
                }
            };
            (m.key.clone(), schema)
        })
        .collect()
}

/// The value of the column named `name` (dotted) inside a message object.
pub(super) fn lookup<'v>(object: &'v Map<String, Value>, name: &str) -> Option<&'v Value> {
    let mut segments = name.split('.');
    let mut value = object.get(segments.next()?)?;
    for s in segments {
        value = value.as_object()?.get(s)?;
    }
    Some(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nests_dotted_names_in_first_appearance_order() {
        let tree = build(["kick", "gait.x", "desired.kick", "gait.theta"]).unwrap();
        let mut out = String::from("{\"tick\":1");
        write_members(&tree, &[1.0, 0.5, f64::NAN, -0.25], &mut out);
        out.push('}');
        assert_eq!(out, r#"{"tick":1,"kick":1.0,"gait":{"x":0.5,"theta":-0.25},"desired":{"kick":null}}"#);
        let parsed: Map<String, Value> = serde_json::from_str(&out).unwrap();
        assert_eq!(lookup(&parsed, "gait.theta"), Some(&json!(-0.25)));
        assert_eq!(lookup(&parsed, "gait.y"), None);
        assert_eq!(lookup(&parsed, "kick.x"), None);
    }

    #[test]
    fn rejects_prefix_collisions_and_empty_segments() {
        assert!(build(["gait", "gait.x"]).unwrap_err().contains("collides"));
        assert!(build(["gait.x", "gait"]).unwrap_err().contains("collides"));
        assert!(build(["a.b", "a.b"]).unwrap_err().contains("collides"));
        assert!(build(["a..b"]).unwrap_err().contains("empty"));
        assert!(build(["x."]).unwrap_err().contains("empty"));
    }
}
