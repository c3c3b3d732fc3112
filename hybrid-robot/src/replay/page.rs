//! `replay.html`: one self-contained page (no network: three.js and the
//! data are inside it) that draws the run in 3-D.
//!
//! three.js (the npm package `three`, version [`THREE_VERSION`], vendored
//! with its licence in `vendor/three/`) is inlined at build time with
//! `include_str!`. The page loads it as ES modules from `data:` URLs named
//! by an import map, so it opens from `file://`, where a browser refuses to
//! load other files as modules. The run itself is the JSON data block of
//! [`super::pack`], in a `<script type="application/json">` element.
//!
//! The page writes its state into `<pre id="replay-status">`: `data-state`
//! is `loading`, then `ready` (or `error`, with `data-errors`, for any
//! uncaught error or rejection: the handler is installed before anything
//! else runs), with the step shown, its mode and period, the screen boxes
//! of both links, the number of resources fetched and the time to ready in
//! ms. A headless browser reads it with `--dump-dom`. The fragment picks
//! the first step shown: `#step=start`, `#step=end`, `#step=bend2`,
//! `#step=120` or `#period=40`.

use super::pack;
use super::scene::Scene;
use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;
use std::sync::OnceLock;

/// The file name of the page.
pub const REPLAY_HTML: &str = "replay.html";

/// The vendored three.js release.
pub const THREE_VERSION: &str = "0.185.1";

/// `build/three.core.min.js` of the vendored release.
pub const THREE_CORE: &str = include_str!("../../vendor/three/three.core.min.js");
/// `build/three.module.min.js`, which imports `./three.core.min.js`.
pub const THREE_MODULE: &str = include_str!("../../vendor/three/three.module.min.js");
/// `examples/jsm/controls/OrbitControls.js`, which imports `three`.
pub const ORBIT_CONTROLS: &str = include_str!("../../vendor/three/OrbitControls.js");
/// three.js's licence (MIT), kept next to it.
pub const THREE_LICENSE: &str = include_str!("../../vendor/three/LICENSE");

const TEMPLATE: &str = include_str!("page.html");
const SCRIPT: &str = include_str!("page.js");

/// How `three.module.min.js` names the core module; a `data:` URL has no
/// base for a relative import, so the page maps this bare name instead.
pub const CORE_IMPORT: &str = "\"./three.core.min.js\"";
const CORE_NAME: &str = "three/core";

fn data_url(js: &str) -> String {
    format!("data:text/javascript;base64,{}", STANDARD.encode(js))
}

/// The import map of the page: `three`, its core and OrbitControls as
/// `data:` URLs (built once).
pub fn import_map() -> &'static str {
    static MAP: OnceLock<String> = OnceLock::new();
    MAP.get_or_init(|| {
        let module = THREE_MODULE.replace(CORE_IMPORT, &format!("\"{CORE_NAME}\""));
        serde_json::json!({
            "imports": {
                CORE_NAME: data_url(THREE_CORE),
                "three": data_url(&module),
                "three/addons/controls/OrbitControls.js": data_url(ORBIT_CONTROLS),
            }
        })
        .to_string()
    })
}

/// `s` safe as HTML text.
fn html_text(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The data block as the text of a `<script>` element: `<` is written
/// `\u003c` (it can only stand inside a JSON string), so no `</script>` or
/// `<!--` in a scenario name can end the element.
pub fn data_text(scene: &Scene) -> String {
    pack::data_block(scene).to_string().replace('<', "\\u003c")
}

/// Fills the `{{NAME}}` slots of `template` in one pass (so text put into
/// one slot is never read as another slot).
fn fill(template: &str, slots: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + slots.iter().map(|(_, v)| v.len()).sum::<usize>());
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        match after
            .find("}}")
            .and_then(|end| slots.iter().find(|(k, _)| *k == &after[..end]))
        {
            Some((k, v)) => {
                out.push_str(v);
                rest = &after[k.len() + 2..];
            }
            None => {
                out.push_str("{{");
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// The page of `scene`.
pub fn render_page(scene: &Scene) -> String {
    fill(
        TEMPLATE,
        &[
            ("TITLE", &html_text(&scene.name)),
            ("IMPORTMAP", import_map()),
            ("DATA", &data_text(scene)),
            ("SCRIPT", SCRIPT),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_module_imports_the_core_by_the_name_the_page_maps() {
        assert_eq!(THREE_MODULE.matches(CORE_IMPORT).count(), 2);
        assert!(!import_map().contains("three.core.min.js"));
        assert!(ORBIT_CONTROLS.contains("from 'three';"));
        // The core's first statement is `const t="185"`, its REVISION.
        assert!(THREE_CORE.contains(&format!("const t=\"{}\"", &THREE_VERSION[2..5])));
        assert!(THREE_LICENSE.starts_with("The MIT License"));
    }

    #[test]
    fn slots_are_filled_once() {
        let t = "a {{X}} b {{Y}} c {{Z}}";
        assert_eq!(
            fill(t, &[("X", "{{Y}}"), ("Y", "2")]),
            "a {{Y}} b 2 c {{Z}}"
        );
    }

    #[test]
    fn the_script_cannot_end_its_element() {
        assert!(!SCRIPT.contains("</script"));
        assert!(!THREE_CORE.contains("</script") && !THREE_MODULE.contains("</script"));
    }
}
