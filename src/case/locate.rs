//! Where a key sits in a case file, and what a misspelt key meant: the
//! line numbers and suggestions of the case-file error messages.
//!
//! [`KeyLines::scan`] reads the TOML text line by line (table headers,
//! arrays of tables counted per name, `key = value` lines, dotted and
//! quoted keys) and records each key's path in the form the validation
//! messages use, e.g. `fluid[1].density`. It is a locator, not a parser:
//! the text has been parsed by `toml` already; a line it cannot place is
//! simply not found, and the message then names the key alone.

/// Key paths of a TOML text and their 1-based line numbers.
#[derive(Clone, Debug, Default)]
pub struct KeyLines {
    keys: Vec<(String, usize)>,
}

/// The key part of a line (before a top-level `=`), with quoted segments
/// unquoted, segments joined by `.`; `None` for a line without a key.
fn key_of(line: &str) -> Option<String> {
    let mut segs = Vec::new();
    let mut cur = String::new();
    let mut quote: Option<char> = None;
    for ch in line.chars() {
        match (quote, ch) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => cur.push(c),
            (None, '"' | '\'') => quote = Some(ch),
            (None, '.') => segs.push(std::mem::take(&mut cur).trim().to_string()),
            (None, '=') => {
                segs.push(cur.trim().to_string());
                return segs.iter().all(|s| !s.is_empty()).then(|| segs.join("."));
            }
            (None, '#' | '[' | ']' | '{' | '}' | ',') => return None,
            (None, c) => cur.push(c),
        }
    }
    None
}

/// A table header `[a.b]` or `[[a]]`: (name, is an array of tables).
fn header_of(line: &str) -> Option<(String, bool)> {
    let t = line.trim();
    let (inner, array) = if let Some(r) = t.strip_prefix("[[") {
        (r.split("]]").next()?, true)
    } else if let Some(r) = t.strip_prefix('[') {
        (r.split(']').next()?, false)
    } else {
        return None;
    };
    let name: Vec<String> = inner
        .split('.')
        .map(|s| s.trim().trim_matches('"').trim_matches('\'').to_string())
        .collect();
    Some((name.join("."), array))
}

/// `a[3].b` → `a.b`.
fn strip_indices(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    let mut depth = 0;
    for c in path.chars() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            c if depth == 0 => out.push(c),
            _ => {}
        }
    }
    out
}

impl KeyLines {
    pub fn scan(text: &str) -> Self {
        let mut keys = Vec::new();
        let mut table = String::new();
        let mut counts: std::collections::HashMap<String, usize> = Default::default();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim_start();
            if line.starts_with('[') {
                if let Some((name, array)) = header_of(line) {
                    table = if array {
                        let n = counts.entry(name.clone()).or_insert(0);
                        *n += 1;
                        format!("{name}[{}]", *n - 1)
                    } else {
                        name
                    };
                    keys.push((table.clone(), i + 1));
                }
                continue;
            }
            if let Some(k) = key_of(line) {
                let path = if table.is_empty() {
                    k
                } else {
                    format!("{table}.{k}")
                };
                keys.push((path, i + 1));
            }
        }
        KeyLines { keys }
    }

    /// The line of `path` (`fluid[1].density`, `case.end_time`); a path
    /// without indices matches the first entry of an array; a key not in
    /// the text gives the line of its table, if that is there.
    pub fn line_of(&self, path: &str) -> Option<usize> {
        self.find(path).map(|(_, l)| l)
    }

    /// The full path (with indices) and line of `path`.
    pub fn find(&self, path: &str) -> Option<(String, usize)> {
        if let Some((p, l)) = self.keys.iter().find(|(p, _)| p == path) {
            return Some((p.clone(), *l));
        }
        let bare = strip_indices(path);
        if let Some((p, l)) = self.keys.iter().find(|(p, _)| strip_indices(p) == bare) {
            return Some((p.clone(), *l));
        }
        // the enclosing table
        let mut cut = path;
        while let Some(i) = cut.rfind('.') {
            cut = &cut[..i];
            if let Some((p, l)) = self.keys.iter().find(|(p, _)| p == cut) {
                return Some((p.clone(), *l));
            }
        }
        None
    }
}

/// Edit distance of two short words.
pub fn levenshtein(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The candidate nearest to `word`, if it is near enough to be what was
/// meant (at most a third of the letters wrong, at least 2 allowed).
pub fn nearest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let lim = (word.chars().count() / 3).max(2);
    candidates
        .iter()
        .map(|c| (levenshtein(word, c), *c))
        .filter(|(d, _)| *d <= lim)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// The names between backquotes in a serde message's "expected one of
/// `a`, `b`" (or "expected `a`" / "expected `a` or `b`").
pub fn expected_names(msg: &str) -> Vec<&str> {
    let Some(i) = msg.find("expected") else {
        return Vec::new();
    };
    let rest = &msg[i..];
    let rest = rest.split('\n').next().unwrap_or(rest);
    rest.split('`').skip(1).step_by(2).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_keys_in_tables_and_arrays_of_tables() {
        let text = "[case]\nname = \"a\" # x\nend_time = 1.0\n\n[[fluid]]\nname = \"air\"\n[[fluid]]\nname = \"fuel\"\ndensity = 800.0\n[surface_tension]\n\"air-fuel\" = 0.02\n[numerics]\nbody_force = [\n  0.0,\n  -9.8]\n";
        let k = KeyLines::scan(text);
        assert_eq!(k.line_of("case.end_time"), Some(3));
        assert_eq!(k.line_of("fluid[1].density"), Some(9));
        assert_eq!(k.line_of("fluid[1].name"), Some(8));
        assert_eq!(
            k.find("fluid.density"),
            Some(("fluid[1].density".into(), 9))
        );
        assert_eq!(k.line_of("surface_tension.air-fuel"), Some(11));
        assert_eq!(k.line_of("numerics.body_force"), Some(13));
        // not in the text: its table
        assert_eq!(k.line_of("numerics.cfl"), Some(12));
        assert_eq!(k.line_of("wall[0].face"), None);
    }

    #[test]
    fn suggests_the_nearest_key() {
        let c = ["cfl", "skin", "kernel", "viscosity_mean", "density_bound"];
        assert_eq!(nearest("cfll", &c), Some("cfl"));
        assert_eq!(nearest("viscosity_maen", &c), Some("viscosity_mean"));
        assert_eq!(nearest("zzzzzzzz", &c), None);
        let m = "unknown field `cfll`, expected one of `kernel`, `cfl`\nin `numerics`";
        assert_eq!(expected_names(m), vec!["kernel", "cfl"]);
    }
}
