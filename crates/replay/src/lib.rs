//! The 3D replay of physics trials (docs/replay.md): trace documents (`gaitlab.trace/1`,
//! written by the lab beside a vetting report) in, one self-contained HTML page out.
//!
//! The page inlines three.js r147 and its OrbitControls (vendored in `vendor/three/`
//! with their MIT licence) and the traces themselves as `<script type=
//! "application/json">` elements, so it opens from a file with no network. This crate
//! writes nothing: the lab writes the page through its one file writer.
//!
//! Public surface: [`page`] and its [`ReplayError`].

#![warn(unreachable_pub)]

use serde_json::Value;

/// The schema tag every trace must carry.
pub(crate) const TRACE_SCHEMA: &str = "gaitlab.trace/1";

const THREE: &str = include_str!("../vendor/three/three.min.js");
const ORBIT: &str = include_str!("../vendor/three/OrbitControls.js");
const TEMPLATE: &str = include_str!("page.html");
const APP: &str = include_str!("page.js");

/// Why a page could not be made from the traces given.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ReplayError {
    #[error("no trace to replay")]
    Empty,
    #[error("{label}: not a trace: {message}")]
    NotATrace { label: String, message: String },
}

/// The replay page of `traces`, given as (label, JSON text of a `gaitlab.trace/1`
/// document), in the order the page's trial selector lists them; the first is shown
/// first. Each document is checked for its schema tag and the fields the page draws
/// from, so that a wrong file is refused here with its label rather than by a blank
/// page.
pub fn page(traces: &[(String, String)]) -> Result<String, ReplayError> {
    if traces.is_empty() {
        return Err(ReplayError::Empty);
    }
    let mut data = String::new();
    for (label, json) in traces {
        check(label, json)?;
        data.push_str(&format!(
            "<script type=\"application/json\" class=\"gaitlab-trace\" data-label=\"{}\">{}</script>\n",
            escape_attr(label),
            embed_json(json.trim_end())
        ));
    }
    // The page is assembled by plain replacement, in an order in which no inserted text
    // can contain a later placeholder (the traces come last: they are user data).
    Ok(TEMPLATE
        .replacen("/*THREE*/", &embed_script(THREE), 1)
        .replacen("/*ORBIT*/", &embed_script(ORBIT), 1)
        .replacen("/*APP*/", &embed_script(APP), 1)
        .replacen("<!--TRACES-->", &data, 1))
}

/// Check the parts of a trace the page relies on.
fn check(label: &str, json: &str) -> Result<(), ReplayError> {
    let bad = |message: String| ReplayError::NotATrace {
        label: label.to_string(),
        message,
    };
    let v: Value = serde_json::from_str(json).map_err(|e| bad(format!("invalid JSON: {e}")))?;
    match v.get("schema").and_then(Value::as_str) {
        Some(TRACE_SCHEMA) => {}
        Some(other) => {
            return Err(bad(format!(
                "schema is {other:?}, expected {TRACE_SCHEMA:?}"
            )))
        }
        None => {
            return Err(bad(format!(
                "no \"schema\" field (expected {TRACE_SCHEMA:?})"
            )))
        }
    }
    let array = |field: &str| {
        v.get(field)
            .and_then(Value::as_array)
            .ok_or_else(|| bad(format!("field \"{field}\" is missing or not an array")))
    };
    let links = array("links")?.len();
    let frames = array("frames")?;
    array("commands")?;
    if frames.is_empty() {
        return Err(bad("no frames recorded".into()));
    }
    for (k, f) in frames.iter().enumerate() {
        let n = f.get("links").and_then(Value::as_array).map(Vec::len);
        if n != Some(links) {
            return Err(bad(format!(
                "frame {k} poses {} links, the trace has {links}",
                n.map_or("no".to_string(), |n| n.to_string())
            )));
        }
    }
    Ok(())
}

/// JSON made safe inside a `<script>` element: `<` only occurs in JSON strings, where
/// `\u003c` means the same, so no `</script>` or `<!--` can end the element early.
fn embed_json(json: &str) -> String {
    json.replace('<', "\\u003c")
}

/// A script's text made safe inside `<script>`: the vendored sources contain no
/// `</script`, but a closing tag in a string would end the element.
fn embed_script(js: &str) -> String {
    js.replace("</script", "<\\/script")
}

fn escape_attr(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(extra: &str) -> String {
        format!(
            r#"{{"schema":"gaitlab.trace/1","links":[{{"name":"body","shapes":[]}}],"commands":[],"frames":[{{"links":[[0,0,0,0,0,0,1]]}}]{extra}}}"#
        )
    }

    #[test]
    fn a_page_inlines_three_js_and_every_trace_and_needs_no_network() {
        let p = page(&[
            ("trial 1".into(), trace("")),
            ("trial 2".into(), trace(r#","note":"</script><!--""#)),
        ])
        .unwrap();
        assert!(p.contains("three.js authors") || p.contains("Three.js Authors"));
        assert!(p.contains("OrbitControls"));
        assert_eq!(p.matches("class=\"gaitlab-trace\"").count(), 2);
        // The user's text cannot close the data element.
        assert!(!p.contains(r#""note":"</script>"#));
        assert!(p.contains(r#"\u003c/script>\u003c!--"#));
        // Nothing is fetched: no external script, stylesheet or module import.
        for needle in ["src=\"http", "href=\"http", "<link ", "import("] {
            assert!(!p.contains(needle), "the page references {needle}");
        }
        assert!(p.starts_with("<!DOCTYPE html>"));
    }

    #[test]
    fn a_file_that_is_not_a_trace_is_refused_with_its_label() {
        assert_eq!(page(&[]), Err(ReplayError::Empty));
        let e = page(&[("trace-3.json".into(), "{".into())]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("trace-3.json: not a trace: invalid JSON"),
            "{e}"
        );
        let e = page(&[("v".into(), r#"{"schema":"gaitlab.vetting/2"}"#.into())]).unwrap_err();
        assert!(
            e.to_string().contains("expected \"gaitlab.trace/1\""),
            "{e}"
        );
        let no_frames = trace("").replace(
            r#""frames":[{"links":[[0,0,0,0,0,0,1]]}]"#,
            r#""frames":[]"#,
        );
        let e = page(&[("t".into(), no_frames)]).unwrap_err();
        assert!(e.to_string().contains("no frames"), "{e}");
        let short = trace("").replace("[[0,0,0,0,0,0,1]]", "[]");
        let e = page(&[("t".into(), short)]).unwrap_err();
        assert!(
            e.to_string()
                .contains("frame 0 poses 0 links, the trace has 1"),
            "{e}"
        );
    }

    #[test]
    fn labels_are_escaped_in_the_page() {
        let p = page(&[("a\"<b>".into(), trace(""))]).unwrap();
        assert!(p.contains("data-label=\"a&quot;&lt;b&gt;\""));
    }
}
