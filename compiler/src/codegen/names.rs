//! Rust names for `.nbh` names: prefixes keep fields apart by kind, raw identifiers or a `_`
//! suffix escape Rust keywords, so any `.nbh` name gives valid, unique Rust.

use proc_macro2::{Ident, Span};

const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern", "false", "fn",
    "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return", "self",
    "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where", "while", "abstract",
    "become", "box", "do", "final", "macro", "override", "priv", "typeof", "unsized", "virtual", "yield", "try",
    "union",
];
/// Keywords that cannot even be raw identifiers.
const NOT_RAW: &[&str] = &["crate", "self", "Self", "super", "_"];

/// An identifier as written, escaped if it is a Rust keyword.
pub fn ident(name: &str) -> Ident {
    if NOT_RAW.contains(&name) {
        Ident::new(&format!("{name}_"), Span::call_site())
    } else if KEYWORDS.contains(&name) {
        Ident::new_raw(name, Span::call_site())
    } else {
        Ident::new(name, Span::call_site())
    }
}

/// `prefix_name`, which is never a keyword; an element of an array, `w[2]`, is `prefix_w__2`.
pub fn prefixed(prefix: &str, name: &str) -> Ident {
    let name = name.replace('[', "__").replace(']', "");
    Ident::new(&format!("{prefix}_{name}"), Span::call_site())
}

pub fn plain(name: &str) -> Ident {
    Ident::new(name, Span::call_site())
}

/// `KidSize` → `kid_size`, for module names.
pub fn snake(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() {
            if i > 0 && !out.ends_with('_') {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        } else {
            out.push(c);
        }
    }
    if KEYWORDS.contains(&out.as_str()) || NOT_RAW.contains(&out.as_str()) {
        out.push('_');
    }
    out
}

/// `left_leg` → `LeftLeg`.
pub fn camel(name: &str) -> String {
    name.split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            match c.next() {
                Some(first) => first.to_ascii_uppercase().to_string() + c.as_str(),
                None => String::new(),
            }
        })
        .collect()
}

/// The field of the robot struct that holds a layer instance: `team.player.soccer` →
/// `team__player__soccer` (double underscores cannot come from one `.nbh` name part); an element
/// of a part array, `leg.joint[3].servo`, is `leg__joint__3__servo`.
pub fn instance_field(path: &str) -> Ident {
    plain(&path.replace(['.', '/', '['], "__").replace(']', ""))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes() {
        assert_eq!(ident("type").to_string(), "r#type");
        assert_eq!(ident("self").to_string(), "self_");
        assert_eq!(ident("gait").to_string(), "gait");
        assert_eq!(snake("KidSize"), "kid_size");
        assert_eq!(snake("Match"), "match_");
        assert_eq!(camel("left_leg"), "LeftLeg");
        assert_eq!(prefixed("s", "w[12]").to_string(), "s_w__12");
    }
}
