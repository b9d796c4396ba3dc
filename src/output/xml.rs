//! Tiny XML helpers shared by the VTU and PVD code: attribute escaping and a
//! tag scanner sufficient for the (flat, machine-written) headers we produce.
//! This is not a general XML parser: text content, CDATA and DTDs are not
//! interpreted, only start/end/empty-element tags and their attributes.

/// Escapes a string for use inside a double-quoted XML attribute value.
pub(crate) fn escape_attr(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            _ => out.push(c),
        }
    }
    out
}

/// Reverses [`escape_attr`]: resolves the five predefined entities and
/// numeric character references.
pub(crate) fn unescape_attr(s: &str) -> Result<String, String> {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(amp) = rest.find('&') {
        out.push_str(&rest[..amp]);
        let after = &rest[amp + 1..];
        let semi = after
            .find(';')
            .ok_or_else(|| format!("unterminated entity in attribute value {s:?}"))?;
        let ent = &after[..semi];
        let c = match ent {
            "amp" => '&',
            "lt" => '<',
            "gt" => '>',
            "quot" => '"',
            "apos" => '\'',
            _ => {
                let code = if let Some(hex) = ent.strip_prefix("#x") {
                    u32::from_str_radix(hex, 16).ok()
                } else if let Some(dec) = ent.strip_prefix('#') {
                    dec.parse::<u32>().ok()
                } else {
                    None
                };
                code.and_then(char::from_u32)
                    .ok_or_else(|| format!("unknown entity &{ent}; in attribute value"))?
            }
        };
        out.push(c);
        rest = &after[semi + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// One markup tag: `<Name a="1">`, `</Name>` or `<Name a="1"/>`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tag {
    pub name: String,
    /// `</Name>`
    pub closing: bool,
    /// `<Name .../>`
    pub self_closing: bool,
    /// Attributes in document order, values unescaped.
    pub attrs: Vec<(String, String)>,
}

impl Tag {
    pub(crate) fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

/// Scans all tags in `text`, skipping the XML declaration / processing
/// instructions (`<?...?>`), comments and `<!...>` declarations. Text between
/// tags is ignored.
pub(crate) fn parse_tags(text: &str) -> Result<Vec<Tag>, String> {
    let mut tags = Vec::new();
    let mut rest = text;
    while let Some(lt) = rest.find('<') {
        rest = &rest[lt..];
        if let Some(r) = rest.strip_prefix("<?") {
            let end = r.find("?>").ok_or("unterminated <? ... ?>")?;
            rest = &r[end + 2..];
            continue;
        }
        if let Some(r) = rest.strip_prefix("<!--") {
            let end = r.find("-->").ok_or("unterminated comment")?;
            rest = &r[end + 3..];
            continue;
        }
        if let Some(r) = rest.strip_prefix("<!") {
            let end = r.find('>').ok_or("unterminated <! ... >")?;
            rest = &r[end + 1..];
            continue;
        }
        let (tag, consumed) = parse_one_tag(rest)?;
        tags.push(tag);
        rest = &rest[consumed..];
    }
    Ok(tags)
}

/// Parses the tag starting at `s[0] == '<'`; returns it and the number of
/// bytes consumed (through the closing `>`).
fn parse_one_tag(s: &str) -> Result<(Tag, usize), String> {
    let b = s.as_bytes();
    let mut i = 1;
    let closing = b.get(i) == Some(&b'/');
    if closing {
        i += 1;
    }
    let name_start = i;
    while i < b.len() && !b[i].is_ascii_whitespace() && b[i] != b'>' && b[i] != b'/' {
        i += 1;
    }
    let name = &s[name_start..i];
    if name.is_empty() {
        return Err(format!("empty tag name near {:?}", snippet(s)));
    }
    let mut attrs = Vec::new();
    let mut self_closing = false;
    loop {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        match b.get(i) {
            None => return Err(format!("unterminated tag <{name}")),
            Some(b'>') => {
                i += 1;
                break;
            }
            Some(b'/') if b.get(i + 1) == Some(&b'>') => {
                self_closing = true;
                i += 2;
                break;
            }
            Some(_) => {}
        }
        let key_start = i;
        while i < b.len() && !b[i].is_ascii_whitespace() && b[i] != b'=' && b[i] != b'>' {
            i += 1;
        }
        let key = &s[key_start..i];
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if b.get(i) != Some(&b'=') {
            return Err(format!("attribute {key:?} of <{name}> has no value"));
        }
        i += 1;
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        let Some(&quote @ (b'"' | b'\'')) = b.get(i) else {
            return Err(format!("attribute {key:?} of <{name}> is not quoted"));
        };
        i += 1;
        let val_start = i;
        while i < b.len() && b[i] != quote {
            i += 1;
        }
        if i >= b.len() {
            return Err(format!(
                "unterminated value of attribute {key:?} in <{name}>"
            ));
        }
        let value = unescape_attr(&s[val_start..i])?;
        i += 1;
        attrs.push((key.to_string(), value));
    }
    Ok((
        Tag {
            name: name.to_string(),
            closing,
            self_closing,
            attrs,
        },
        i,
    ))
}

fn snippet(s: &str) -> &str {
    let mut end = s.len().min(40);
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    &s[..end]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_roundtrip() {
        let s = "a&b<c>d\"e'f\ng\th é";
        assert_eq!(unescape_attr(&escape_attr(s)).as_deref(), Ok(s));
    }

    #[test]
    fn scans_tags() {
        let t = parse_tags("<?xml version=\"1.0\"?>\n<!-- c --><A x=\"1\" y='a&amp;b'>\n<B/></A>")
            .expect("parse");
        assert_eq!(t.len(), 3);
        assert_eq!(t[0].name, "A");
        assert_eq!(t[0].attr("y"), Some("a&b"));
        assert!(t[1].self_closing);
        assert!(t[2].closing);
    }
}
