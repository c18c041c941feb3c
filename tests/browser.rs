//! The 3D replay in a real browser (issue 14 item 2, docs/replay.md): a short frozen
//! vetting recorded with `vet --replay`, its `replay.html` opened in headless Chromium
//! with software WebGL (SwiftShader). Checks: no console message but SwiftShader's own
//! performance notes, no error seen by the page, a screenshot that is not blank and
//! shows the robot's blue body and orange legs, the timeline reaching the last frame
//! when played (`?autoplay=fast`), and the page reporting its load time (printed, not
//! asserted: a time measured in a test depends on what else the machine runs;
//! docs/replay.md gives the measured figures).
//!
//! Chromium is Debian's `chromium` (`GAITLAB_CHROMIUM` names another binary). Without it
//! the test skips, unless `GAITLAB_REQUIRE_CHROMIUM=1` (CI sets it, after `.ci/run`
//! installs the package).

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::Command as Process;

/// The chromium to run, if there is one.
fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("GAITLAB_CHROMIUM") {
        let p = PathBuf::from(p);
        assert!(
            p.exists(),
            "GAITLAB_CHROMIUM={} does not exist",
            p.display()
        );
        return Some(p);
    }
    let runs = Process::new("chromium")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    runs.then(|| PathBuf::from("chromium"))
}

/// The chromium to run, or `None` (after saying so) to skip.
fn chromium_or_skip() -> Option<PathBuf> {
    let found = chromium();
    if found.is_none() {
        let how = "install it with `apt-get install -y --no-install-recommends chromium`";
        assert!(
            std::env::var("GAITLAB_REQUIRE_CHROMIUM").as_deref() != Ok("1"),
            "GAITLAB_REQUIRE_CHROMIUM=1 but there is no chromium (nor GAITLAB_CHROMIUM); {how}"
        );
        eprintln!("skipped: no chromium; {how}");
    }
    found
}

/// Run headless chromium on `url` with `extra` flags (a screenshot or a DOM dump);
/// returns (stdout, the console lines of stderr).
fn headless(chromium: &Path, profile: &Path, url: &str, extra: &[String]) -> (String, Vec<String>) {
    let out = Process::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--use-gl=swiftshader",
            "--no-first-run",
            "--virtual-time-budget=10000",
            "--window-size=1000,700",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Every console message (log, warning or error alike: chromium logs them all as
    // INFO:CONSOLE) and every uncaught exception.
    let console = stderr
        .lines()
        .filter(|l| l.contains("CONSOLE") || l.contains("Uncaught"))
        .map(str::to_string)
        .collect();
    assert!(
        out.status.success(),
        "chromium failed ({}): {stderr}",
        out.status
    );
    (String::from_utf8_lossy(&out.stdout).into_owned(), console)
}

/// Console lines that are not SwiftShader's performance notes (`GL Driver Message
/// (OpenGL, Performance, ...)`, e.g. "GPU stall due to ReadPixels" when the screenshot
/// reads the canvas): anything else, a log line included, is a failure.
fn unexpected(console: &[String]) -> Vec<&String> {
    console
        .iter()
        .filter(|l| !l.contains("GL Driver Message (OpenGL, Performance"))
        .collect()
}

/// The value of `data-NAME` on <body> in a DOM dump.
fn body_data(dom: &str, name: &str) -> Option<String> {
    let body = &dom[dom.find("<body")?..];
    let tag = &body[..body.find('>')?];
    let key = format!("data-{name}=\"");
    let at = tag.find(&key)? + key.len();
    Some(tag[at..].split('"').next()?.to_string())
}

struct Picture {
    width: usize,
    rgb: Vec<[u8; 3]>,
}

fn decode(path: &Path) -> Picture {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(
        channels >= 3,
        "a colour screenshot, got {:?}",
        info.color_type
    );
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let rgb = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    Picture {
        width: info.width as usize,
        rgb,
    }
}

#[test]
fn the_replay_page_draws_the_robot_and_plays_to_the_last_frame_in_headless_chromium() {
    let Some(chromium) = chromium_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let learn = dir.path().join("learn");
    let o = gaitlab(&[
        "learn",
        "--seed",
        "4",
        "--episodes",
        "30",
        "--out",
        s(&learn),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let vet = dir.path().join("vet");
    let rules = learn.join("rules.json");
    let o = gaitlab(&[
        "vet",
        "--rules",
        s(&rules),
        "--frozen",
        "--trials",
        "2",
        "--replay",
        "--out",
        s(&vet),
        "--quiet",
    ]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", stderr(&o));
    let page = vet.join("replay.html");
    assert!(page.is_file());
    let url = format!("file://{}", page.display());

    // The last frame, as a picture.
    let shot = dir.path().join("shot.png");
    let (_, console) = headless(
        &chromium,
        &dir.path().join("profile-1"),
        &format!("{url}#frame=last"),
        &[format!("--screenshot={}", shot.display())],
    );
    assert!(unexpected(&console).is_empty(), "console: {console:#?}");
    let pic = decode(&shot);
    assert_eq!(pic.width, 1000);
    let mut colours: Vec<[u8; 3]> = pic.rgb.clone();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 200,
        "{} colours: a blank page?",
        colours.len()
    );
    // The robot: the body's blue (#2f6fb0, lit) and the legs' orange (#e08a2c, lit).
    let count = |f: &dyn Fn(i32, i32, i32) -> bool| {
        pic.rgb
            .iter()
            .filter(|p| f(i32::from(p[0]), i32::from(p[1]), i32::from(p[2])))
            .count()
    };
    let blue = count(&|r, g, b| b > r + 60 && b > g + 20);
    let orange = count(&|r, g, b| r > g + 50 && g > b + 40);
    assert!(
        blue > 2_000,
        "{blue} body-blue pixels: the robot is not drawn"
    );
    assert!(
        orange > 1_000,
        "{orange} leg-orange pixels: the legs are not drawn"
    );

    // Played to the end, as a DOM the page annotates.
    let (dom, console) = headless(
        &chromium,
        &dir.path().join("profile-2"),
        &format!("{url}?autoplay=fast"),
        &["--dump-dom".to_string()],
    );
    assert!(unexpected(&console).is_empty(), "console: {console:#?}");
    assert_eq!(body_data(&dom, "error"), None, "the page saw an error");
    assert_eq!(
        body_data(&dom, "ready").as_deref(),
        Some("1"),
        "never ready"
    );
    let frames: usize = body_data(&dom, "frames").unwrap().parse().unwrap();
    let frame: usize = body_data(&dom, "frame").unwrap().parse().unwrap();
    assert!(frames > 10, "{frames} frames");
    assert_eq!(
        frame,
        frames - 1,
        "the timeline stopped at {frame} of {frames}"
    );
    assert_eq!(body_data(&dom, "last").as_deref(), Some("1"));
    // Both trials are in the selector.
    assert_eq!(
        dom.matches("<option value=\"").count() - 8,
        2,
        "two trials (8 speeds)"
    );
    let load: u64 = body_data(&dom, "load-ms").unwrap().parse().unwrap();
    eprintln!("replay.html: first picture {load} ms after navigation");
}
