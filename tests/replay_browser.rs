//! `replay.html` in a real browser: headless Chromium opens the page of
//! Type 2 and of a 10,000-period run from `file://`, must find it ready
//! with no JavaScript error and no resource fetched, steps the timeline to
//! the start and the end (the page reads `#step=...`), takes screenshots,
//! and checks that they differ and that the page's own link colours are
//! drawn where the page says the links are.
//!
//! Not part of `cargo test` (a fresh machine has no browser): `.ci/run`
//! installs chromium and runs `cargo test --release --test replay_browser`.
//! Without chromium the tests fail; they never pass silently. Set
//! `REPLAY_SCREENSHOTS=docs` to also copy the Type 2 screenshots there.

use hybrid_robot::replay::pack::colours;
use hybrid_robot_cli::app::{self, RunArgs};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const WIDTH: u32 = 1280;
const HEIGHT: u32 = 800;

fn chromium() -> PathBuf {
    let name = std::env::var("CHROMIUM").unwrap_or_else(|_| "chromium".into());
    let found = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|p| p.join(&name))
            .find(|p| p.is_file())
    });
    found.unwrap_or_else(|| {
        panic!("`{name}` is not on PATH: install it (apt-get install -y chromium) or set CHROMIUM")
    })
}

/// Runs headless chromium on `url` with `extra` flags; returns stdout.
fn browse(extra: &[String], url: &str) -> String {
    let profile = tempfile::tempdir().unwrap();
    let mut child = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
            "--virtual-time-budget=20000",
            &format!("--window-size={WIDTH},{HEIGHT}"),
            &format!("--user-data-dir={}", profile.path().display()),
        ])
        .args(extra)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Read while it runs: a dumped DOM of a few MB would fill the pipe.
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut text = Vec::new();
        std::io::Read::read_to_end(&mut stdout, &mut text).map(|_| text)
    });
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(180) {
            let _ = child.kill();
            panic!("chromium did not finish in 180 s on {url}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    String::from_utf8_lossy(&reader.join().unwrap().unwrap()).into_owned()
}

/// The `data-*` attributes of the page's status element, from the DOM.
fn status(dom: &str) -> BTreeMap<String, String> {
    let open = "<pre id=\"replay-status\"";
    let start = dom.find(open).unwrap_or_else(|| {
        panic!(
            "no status element in the DOM:\n{}",
            &dom[..dom.len().min(2000)]
        )
    });
    let tag = &dom[start + open.len()..];
    let tag = &tag[..tag.find('>').unwrap()];
    let mut attrs = BTreeMap::new();
    let mut rest = tag;
    while let Some(eq) = rest.find("=\"") {
        let name = rest[..eq].trim().trim_start_matches("data-").to_string();
        let after = &rest[eq + 2..];
        let end = after.find('"').unwrap();
        let value = after[..end]
            .replace("&quot;", "\"")
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&amp;", "&");
        attrs.insert(name, value);
        rest = &after[end + 1..];
    }
    attrs
}

/// The page at `fragment`, its canvas fixed to the size the window leaves
/// it (so the screen boxes it reports hold in the screenshot).
fn url(page: &Path, fragment: &str) -> String {
    format!(
        "file://{}#{fragment}&canvas={WIDTH}x{}",
        page.display(),
        HEIGHT - BAR
    )
}

/// The height of the page's control bar, px.
const BAR: u32 = 64;

struct Shot {
    width: u32,
    height: u32,
    rgb: Vec<[u8; 3]>,
}

/// Opens `page` at `fragment` once, dumping the DOM and taking a
/// screenshot into `file`: the status must be ready with no error and
/// nothing fetched.
fn open(page: &Path, fragment: &str, file: &Path) -> (BTreeMap<String, String>, Shot) {
    let dom = browse(
        &[
            "--dump-dom".into(),
            format!("--screenshot={}", file.display()),
        ],
        &url(page, fragment),
    );
    let s = status(&dom);
    assert_eq!(
        s.get("state").map(String::as_str),
        Some("ready"),
        "{fragment}: {s:?}"
    );
    assert_eq!(s.get("errors"), None, "{fragment}: {s:?}");
    assert_eq!(
        s["resources"], "0",
        "{fragment}: the page fetched something"
    );
    assert_eq!(s["canvas"], format!("0,0,{WIDTH},{}", HEIGHT - BAR));
    (s, read_png(file))
}

fn read_png(file: &Path) -> Shot {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(file)
            .unwrap_or_else(|e| panic!("no screenshot {}: {e}", file.display())),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let rgb = buf[..info.buffer_size()]
        .chunks_exact(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    Shot {
        width: info.width,
        height: info.height,
        rgb,
    }
}

fn hex(c: &str) -> [u8; 3] {
    let v = |i: usize| u8::from_str_radix(&c[i..i + 2], 16).unwrap();
    [v(1), v(3), v(5)]
}

/// Hue (degrees), saturation and value of a colour.
fn hsv(c: [u8; 3]) -> (f64, f64, f64) {
    let [r, g, b] = c.map(|v| v as f64 / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    let h = if d == 0.0 {
        0.0
    } else if max == r {
        60.0 * (((g - b) / d).rem_euclid(6.0))
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    (h, if max == 0.0 { 0.0 } else { d / max }, max)
}

/// Pixels in `bx` (x0,y0,x1,y1, grown by `margin`) of the hue of `colour`
/// (within 12 degrees, saturated and bright enough to be a lit sphere).
fn pixels_of(shot: &Shot, bx: &str, margin: i64, colour: &str) -> usize {
    let b: Vec<i64> = bx.split(',').map(|v| v.parse().unwrap()).collect();
    let (h0, _, _) = hsv(hex(colour));
    let (x0, y0) = ((b[0] - margin).max(0), (b[1] - margin).max(0));
    let x1 = (b[2] + margin).min(shot.width as i64 - 1);
    let y1 = (b[3] + margin).min(shot.height as i64 - 1);
    let mut n = 0;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (h, s, v) = hsv(shot.rgb[(y * shot.width as i64 + x) as usize]);
            let dh = (h - h0).abs().min(360.0 - (h - h0).abs());
            if dh < 12.0 && s > 0.45 && v > 0.25 {
                n += 1;
            }
        }
    }
    n
}

/// The link colours are drawn inside the boxes the page reports, and not
/// much of them elsewhere on the canvas (where nothing of that hue is
/// drawn). The control bar below the canvas is the browser's: its slider
/// track is drawn in the browser's accent colour, a blue near link 2's.
fn check_links(shot: &Shot, s: &BTreeMap<String, String>, what: &str) {
    assert_eq!((shot.width, shot.height), (WIDTH, HEIGHT));
    let margin = 40;
    for (bx, colour) in [("link1-box", colours::LINK1), ("link2-box", colours::LINK2)] {
        let inside = pixels_of(shot, &s[bx], margin, colour);
        let all = pixels_of(shot, &s["canvas"], 0, colour);
        assert!(
            inside >= 400,
            "{what}: {inside} pixels of {colour} in {bx} {}",
            s[bx]
        );
        assert!(
            inside as f64 >= 0.9 * all as f64,
            "{what}: {inside} of {all} pixels of {colour} inside {bx}"
        );
    }
}

fn differing(a: &Shot, b: &Shot) -> usize {
    a.rgb.iter().zip(&b.rgb).filter(|(p, q)| p != q).count()
}

/// Writes the page of `scenario` (with `run`, into `dir`) and checks it.
/// Returns the run's control periods and the page's size in bytes.
fn check_page(scenario: &Path, dir: &Path, docs: Option<&Path>) -> (u64, u64) {
    let name = scenario.file_stem().unwrap().to_string_lossy().into_owned();
    let out = dir.join(&name);
    app::run(&RunArgs {
        scenario: scenario.to_path_buf(),
        out: Some(out.clone()),
        json: false,
        mcap: false,
        controller: None,
        monitor: false,
        set: Vec::new(),
    })
    .unwrap();
    let page = out.join("replay.html");
    let bytes = std::fs::metadata(&page).unwrap().len();
    let (start, a) = open(&page, "step=start", &dir.join(format!("{name}-start.png")));
    let (end, b) = open(&page, "step=end", &dir.join(format!("{name}-end.png")));
    let steps: usize = start["steps"].parse().unwrap();
    assert_eq!(start["step"], "0");
    assert_eq!(end["step"], (steps - 1).to_string());
    assert_eq!(start["mode"], "q1");
    let changed = differing(&a, &b);
    assert!(
        changed > 2_000,
        "{name}: start and end differ in {changed} pixels"
    );
    check_links(&a, &start, &format!("{name} start"));
    check_links(&b, &end, &format!("{name} end"));
    println!(
        "replay {name}: {:.2} MB, {steps} steps, {} periods, ready in {} ms (start) and {} ms (end); \
         start and end screenshots differ in {changed} pixels",
        bytes as f64 / 1e6,
        end["period"],
        start["ready-ms"],
        end["ready-ms"]
    );
    if let Some(docs) = docs {
        for k in [1, 2] {
            let fragment = format!("step=bend{k}");
            let file = docs.join(format!("replay-{name}-bend{k}.png"));
            let (s, shot) = open(&page, &fragment, &file);
            check_links(&shot, &s, &fragment);
            assert_eq!(s["mode"], "q3", "{fragment}");
            println!(
                "replay {name}: {fragment} at period {} -> {}",
                s["period"],
                file.display()
            );
        }
    }
    (end["period"].parse().unwrap(), bytes)
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn type2_opens_steps_and_draws_the_arm() {
    let tmp = tempfile::tempdir().unwrap();
    let docs = std::env::var_os("REPLAY_SCREENSHOTS").map(|d| root().join(d));
    let docs = docs.as_deref().unwrap_or(tmp.path());
    check_page(
        &root().join("spec/scenarios/type2-long-line.toml"),
        tmp.path(),
        Some(docs),
    );
}

#[test]
fn a_ten_thousand_period_run_opens_and_steps() {
    let tmp = tempfile::tempdir().unwrap();
    let (periods, bytes) = check_page(
        &root().join("spec/scenarios/long-10k-periods.toml"),
        tmp.path(),
        None,
    );
    assert!(periods >= 10_000, "the long run has only {periods} periods");
    assert!(bytes < 5_000_000, "the long run's page has {bytes} bytes");
}

#[test]
fn a_page_error_is_reported_not_missed() {
    // The same page with its data block cut short must come back as an
    // error, not as ready: the check above can fail.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("t2");
    app::run(&RunArgs {
        scenario: root().join("spec/scenarios/type2-long-line.toml"),
        out: Some(out.clone()),
        json: false,
        mcap: false,
        controller: None,
        monitor: false,
        set: Vec::new(),
    })
    .unwrap();
    let html = std::fs::read_to_string(out.join("replay.html")).unwrap();
    let broken = html.replacen("\"columns\":{", "\"columns\":{\"x\":", 1);
    assert_ne!(broken, html);
    let page = tmp.path().join("broken.html");
    std::fs::write(&page, broken).unwrap();
    let s = status(&browse(&["--dump-dom".into()], &url(&page, "step=end")));
    assert_eq!(s["state"], "error", "{s:?}");
    assert!(!s["errors"].is_empty());
}
