//! Pointing at the element a parse error comes from: urdf_rs's own messages give no
//! position, so the elements directly under `<robot>` are found by a minimal scan and the
//! first one urdf_rs rejects on its own is named.

/// Best effort to say where a parse error is: the first element directly under
/// `<robot>` that urdf_rs rejects when parsed alone.
pub(crate) fn failing_element(xml: &str) -> Option<String> {
    top_level_elements(xml).into_iter().find_map(|(tag, text)| {
        let probe = format!("<robot name=\"probe\">{text}</robot>");
        urdf_rs::read_from_string(&probe).is_err().then(|| {
            let open = &text[..tag_end(text).unwrap_or(text.len())];
            match attribute(open, "name") {
                Some(name) => format!("{tag} `{name}`"),
                None => format!("a <{tag}> element"),
            }
        })
    })
}

/// The elements directly under the root element, as (tag name, full text), found by a
/// minimal scan that skips comments, processing instructions, CDATA and declarations.
/// It only has to be good enough to point at an element; urdf_rs does the parsing.
fn top_level_elements(xml: &str) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    let mut depth = 0usize;
    let (mut open_at, mut open_name) = (0usize, "");
    let mut i = 0;
    while let Some(offset) = xml[i..].find('<') {
        let start = i + offset;
        let rest = &xml[start..];
        let skip = |end: &str| rest.find(end).map(|e| start + e + end.len());
        let next = if rest.starts_with("<!--") {
            skip("-->")
        } else if rest.starts_with("<?") {
            skip("?>")
        } else if rest.starts_with("<![CDATA[") {
            skip("]]>")
        } else if rest.starts_with("<!") {
            skip(">")
        } else {
            tag_end(rest).map(|e| {
                let end = start + e + 1;
                let tag = &xml[start..end];
                if tag.starts_with("</") {
                    depth = depth.saturating_sub(1);
                    if depth == 1 {
                        out.push((open_name, &xml[open_at..end]));
                    }
                } else {
                    let name = tag[1..]
                        .split(|c: char| c.is_whitespace() || c == '/' || c == '>')
                        .next()
                        .unwrap_or("");
                    let self_closing = tag.ends_with("/>");
                    if depth == 1 {
                        (open_at, open_name) = (start, name);
                        if self_closing {
                            out.push((name, tag));
                        }
                    }
                    if !self_closing {
                        depth += 1;
                    }
                }
                end
            })
        };
        match next {
            Some(n) => i = n,
            None => break,
        }
    }
    out
}

/// Index of the `>` closing the tag that `text` starts with, outside quoted values.
fn tag_end(text: &str) -> Option<usize> {
    let mut quote = None;
    for (k, c) in text.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '>') => return Some(k),
            _ => {}
        }
    }
    None
}

/// Value of attribute `key` in an opening tag (simple quoted values only).
fn attribute<'t>(tag: &'t str, key: &str) -> Option<&'t str> {
    let mut rest = tag;
    while let Some(k) = rest.find(key) {
        let before = rest[..k].chars().last();
        let after = rest[k + key.len()..].trim_start();
        rest = &rest[k + key.len()..];
        if !before.is_some_and(char::is_whitespace) {
            continue;
        }
        if let Some(value) = after.strip_prefix('=') {
            let value = value.trim_start();
            let quote = value.chars().next()?;
            if quote == '"' || quote == '\'' {
                let body = &value[1..];
                return body.find(quote).map(|e| &body[..e]);
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scanner_finds_top_level_elements_only() {
        let xml = r#"<?xml version="1.0"?>
<!-- <link name="commented"/> -->
<robot name="r">
  <link name="a" note='x > y'><visual><material name="m"/></visual></link>
  <transmission name="t"><joint name="inner"/></transmission>
  <joint name="j" type="fixed"/>
</robot>"#;
        let found: Vec<(&str, Option<&str>)> = top_level_elements(xml)
            .into_iter()
            .map(|(tag, text)| (tag, attribute(text, "name")))
            .collect();
        assert_eq!(
            found,
            [
                ("link", Some("a")),
                ("transmission", Some("t")),
                ("joint", Some("j"))
            ]
        );
        assert_eq!(
            attribute("<joint xname=\"no\" name = 'yes'>", "name"),
            Some("yes")
        );
        // Truncated input ends the scan without panicking.
        assert!(top_level_elements("<robot><link name=\"a").is_empty());
    }
}
