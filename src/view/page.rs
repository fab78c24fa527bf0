//! The page: the template with its style, script and data inlined.

use serde_json::{json, Value};

const TEMPLATE: &str = include_str!("template/viewer.html");
const STYLE: &str = include_str!("template/viewer.css");
const SCRIPT: &str = include_str!("template/viewer.js");

/// JSON that can sit inside a `<script>` element.
fn inline_json(v: &Value) -> String {
    v.to_string()
        .replace('<', "\\u003c")
        .replace('>', "\\u003e")
        .replace('&', "\\u0026")
}

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page with `data` (see [`super::page`]) and the title `title`.
pub fn page_html(title: &str, data: &Value) -> String {
    TEMPLATE
        .replace("{{TITLE}}", &escape_html(title))
        .replace("/*{{STYLE}}*/", STYLE)
        .replace("/*{{SCRIPT}}*/", SCRIPT)
        .replace("{{DATA}}", &inline_json(data))
}

/// A page that shows `message` (why the file cannot be shown) instead of a motion.
pub fn error_page(message: &str) -> String {
    page_html(
        "crocus view: error",
        &json!({"version": 1, "title": "crocus view", "runs": [], "error": message}),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_cannot_close_its_script_element() {
        let html = page_html("a <b>", &json!({"label": "</script><script>alert(1)</script>"}));
        assert!(!html.contains("</script><script>alert"));
        assert!(html.contains("a &lt;b&gt;"));
        let start = html.find("id=\"crocus-data\">").unwrap() + "id=\"crocus-data\">".len();
        let end = start + html[start..].find("</script>").unwrap();
        let back: Value = serde_json::from_str(&html[start..end]).unwrap();
        assert_eq!(back["label"], "</script><script>alert(1)</script>");
    }
}
