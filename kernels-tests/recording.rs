//! Recordings: Panoptic folders and compact files round trip; Panoptic's
//! several bodies, missing joints and dropped frames; bad files named by
//! their file, frame or line.

use bodygen::Error;
use bodygen::recording::{Recording, joint};
use glam::DVec3;

mod support;
use support::{temp_dir, trial};

#[test]
fn panoptic_and_compact_round_trip() {
    let (_, t) = trial("standing", "female", 5, 0.01, 2);
    let dir = temp_dir("roundtrip");
    t.recording
        .write_panoptic(&dir.join("pan"))
        .expect("write panoptic");
    t.recording
        .write_compact(&dir.join("rec.csv"))
        .expect("write compact");
    let pan = Recording::load(&dir.join("pan"), None).expect("read panoptic");
    let compact = Recording::load(&dir.join("rec.csv"), None).expect("read compact");
    assert_eq!(
        compact.frames, t.recording.frames,
        "the compact file is lossless"
    );
    assert_eq!(pan.frames.len(), t.recording.frames.len());
    for (a, b) in pan.frames.iter().zip(&t.recording.frames) {
        assert!((a.time - b.time).abs() < 1e-9);
        for (ja, jb) in a.joints.iter().zip(&b.joints) {
            let (ja, jb) = (ja.expect("joint"), jb.expect("joint"));
            assert!(
                (ja.position - jb.position).length() < 1e-9,
                "cm ↔ m and y-down ↔ z-up are inverse"
            );
        }
    }
}

fn frame(id: i64, joints: &[f64]) -> String {
    let list: Vec<String> = joints.iter().map(|x| x.to_string()).collect();
    format!(r#"{{"id": {id}, "joints19": [{}]}}"#, list.join(","))
}

#[test]
fn panoptic_bodies_missing_joints_dropped_frames_and_bad_files() {
    let dir = temp_dir("panoptic");
    let mut joints = vec![0.0; 76];
    for k in 0..19 {
        joints[4 * k] = k as f64;
        joints[4 * k + 1] = -100.0;
        joints[4 * k + 2] = 50.0;
        joints[4 * k + 3] = 0.9;
    }
    let mut weak = joints.clone();
    weak[4 * joint::R_WRIST + 3] = 0.05;
    let write = |n: u32, body: String| {
        std::fs::write(
            dir.join(format!("body3DScene_{n:08}.json")),
            format!(
                r#"{{"univTime": {}, "bodies": [{body}]}}"#,
                1000.0 + n as f64 * 33.3667
            ),
        )
        .expect("write")
    };
    write(10, format!("{},{}", frame(1, &joints), frame(4, &joints)));
    write(11, format!("{},{}", frame(1, &weak), frame(4, &joints)));
    write(12, frame(4, &joints));
    match Recording::load(&dir, None) {
        Err(Error::Invalid(m)) => assert!(
            m.contains("several bodies") && m.contains("frame 10"),
            "{m}"
        ),
        other => panic!("expected a choice of bodies, got {other:?}"),
    }
    let rec = Recording::load(&dir, Some(1)).expect("body 1");
    assert_eq!(rec.frames.len(), 3);
    assert!((rec.frames[1].time - 0.0333667).abs() < 1e-9);
    let p = rec.frames[0].joints[joint::NECK].expect("neck").position;
    assert!(
        (p - DVec3::new(0.0, 0.5, 1.0)).length() < 1e-12,
        "cm, y down → m, z up: {p}"
    );
    assert!(
        rec.frames[1].joints[joint::R_WRIST].is_none(),
        "low confidence is missing"
    );
    let report = rec.report();
    assert_eq!((report.dropped, report.missing_joints), (1, 1), "{report}");
    std::fs::write(
        dir.join("body3DScene_00000013.json"),
        r#"{"bodies": [{"id": 1, "joints19": [1, 2]}]}"#,
    )
    .expect("write");
    match Recording::load(&dir, Some(1)) {
        Err(Error::Invalid(m)) => assert!(
            m.contains("body3DScene_00000013.json") && m.contains("frame 13") && m.contains("76"),
            "{m}"
        ),
        other => panic!("expected a located error, got {other:?}"),
    }
    std::fs::write(
        dir.join("body3DScene_00000013.json"),
        r#"{"bodies": [{"id": 1, "joints19": "#,
    )
    .expect("write");
    match Recording::load(&dir, Some(1)) {
        Err(Error::Invalid(m)) => assert!(
            m.contains("frame 13") && m.contains("malformed JSON"),
            "{m}"
        ),
        other => panic!("expected a located error, got {other:?}"),
    }
    let empty = temp_dir("empty");
    assert!(Recording::load(&empty, None).is_err());
}

#[test]
fn compact_file_errors_name_the_line() {
    let (_, t) = trial("standing", "male", 1, 0.0, 1);
    let dir = temp_dir("compact");
    let path = dir.join("rec.csv");
    t.recording.write_compact(&path).expect("write");
    let text = std::fs::read_to_string(&path).expect("read");
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[3] = lines[3].replacen(',', ",x", 3);
    std::fs::write(&path, lines.join("\n")).expect("write");
    match Recording::load(&path, None) {
        Err(Error::Csv { line, message, .. }) => assert!(
            line == 4 && message.contains("not a number"),
            "{line}: {message}"
        ),
        other => panic!("expected a located CSV error, got {other:?}"),
    }
    // A row cut short: its own line, once.
    let mut cut: Vec<String> = text.lines().map(str::to_string).collect();
    cut[5] = cut[5].split(',').take(5).collect::<Vec<_>>().join(",");
    std::fs::write(&path, cut.join("\n")).expect("write");
    let columns = text.lines().next().expect("header").split(',').count();
    match Recording::load(&path, None) {
        Err(Error::Csv { line, message, .. }) => assert!(
            line == 6 && message == format!("the row has 5 columns, the header {columns}"),
            "{line}: {message}"
        ),
        other => panic!("expected a located CSV error, got {other:?}"),
    }
    // A header with a misspelt joint, one column short, one too many: the
    // error names the column.
    let header = text.lines().next().expect("header").to_string();
    let body: Vec<&str> = text.lines().skip(1).collect();
    let columns: Vec<&str> = header.split(',').collect();
    let misspelt = header.replacen("r_wrist.x", "r_wristy.x", 1);
    let short = columns[..columns.len() - 1].join(",");
    let long = format!("{header},extra");
    for (bad, says) in [
        (
            misspelt.as_str(),
            "is \"r_wristy.x\", where \"r_wrist.x\" belongs".to_string(),
        ),
        (
            short.as_str(),
            format!("ends after {} columns", columns.len() - 1),
        ),
        (long.as_str(), "(\"extra\") is one too many".to_string()),
    ] {
        std::fs::write(&path, format!("{bad}\n{}", body.join("\n"))).expect("write");
        match Recording::load(&path, None) {
            Err(Error::Csv { line, message, .. }) => {
                assert!(line == 1 && message.contains(&says), "{line}: {message}")
            }
            other => panic!("expected a located CSV error, got {other:?}"),
        }
    }
}
