//! The MJCF loader meets hostile input calmly: every malformed file is an
//! error located at its file, line and column, with a message that says what
//! is wrong; mutated files (proptest) never panic, hang or allocate without
//! bound.

use std::path::Path;
use std::time::{Duration, Instant};

use bodygen::Error;
use bodygen::mjcf::load_str;
use proptest::prelude::*;

const ACTOR: &str = include_str!("../scenes/actors/male.xml");
const CHAIN: &str = include_str!("models/chain.xml");

/// Loads `xml`, expecting an MJCF error at `line` whose message contains `needle`.
#[track_caller]
fn rejects(xml: &str, line: u32, needle: &str) {
    match load_str(xml, Path::new("bad.xml")) {
        Err(Error::Mjcf {
            file,
            line: l,
            message,
            ..
        }) => {
            assert_eq!(file, Path::new("bad.xml"));
            assert_eq!(l, line, "wrong line for: {message}");
            assert!(
                message.contains(needle),
                "message \"{message}\" lacks \"{needle}\""
            );
        }
        Err(other) => panic!("expected a located MJCF error containing \"{needle}\", got: {other}"),
        Ok(_) => panic!("accepted a file that should fail with \"{needle}\""),
    }
}

/// A one-body model with `body` as the body's contents (line 3 onwards).
fn with_body(body: &str) -> String {
    format!("<mujoco>\n<worldbody><body name=\"b\">\n{body}\n</body></worldbody>\n</mujoco>")
}

#[test]
fn malformed_files_are_located_errors() {
    rejects(
        "<mujoco>\n<worldbody>\n<body>\n</worldbody>",
        4,
        "malformed XML",
    );
    rejects("<mujoco>\n<tendon/>\n</mujoco>", 2, "<tendon> is outside");
    rejects("<robot/>", 1, "starts with <mujoco>");
    rejects(
        &with_body("<geom size=\"0.1\" friction=\"1 0 0\"/>"),
        3,
        "'friction'",
    );
    rejects(
        &with_body("<geom size=\"0.1x\"/>"),
        3,
        "\"0.1x\" is not a number",
    );
    rejects(&with_body("<geom size=\"nan\"/>"), 3, "not a finite number");
    rejects(
        &with_body("<geom size=\"1e999\"/>"),
        3,
        "not a finite number",
    );
    rejects(&with_body("<geom size=\"1e300\"/>"), 3, "overflows");
    rejects(&with_body("<geom type=\"capsule\"/>"), 3, "needs size");
    rejects(
        &with_body("<geom type=\"box\" size=\"0.1 0.1\"/>"),
        3,
        "three half-sizes",
    );
    rejects(&with_body("<geom type=\"mesh\"/>"), 3, "outside the subset");
    rejects(
        &with_body("<geom type=\"box\" size=\"1 1 1\" fromto=\"0 0 0 1 1 1\"/>"),
        3,
        "fromto is only",
    );
    rejects(
        &with_body("<geom size=\"0.1\" density=\"-5\"/>"),
        3,
        "must not be negative",
    );
    rejects(
        &with_body("<geom size=\"0.1\" pos=\"1 2 3 4\"/>"),
        3,
        "more than 3 numbers",
    );
    rejects(
        &with_body("<geom size=\"0.1\" quat=\"1 0 0 0\" euler=\"0 0 1\"/>"),
        3,
        "keep one",
    );
    rejects(
        &with_body("<geom size=\"0.1\" quat=\"0 0 0 0\"/>"),
        3,
        "zero-length",
    );
    rejects(
        &with_body("<joint type=\"ball\"/><geom size=\"0.1\"/>"),
        3,
        "hinge and slide",
    );
    rejects(
        &with_body("<joint range=\"10 -10\"/><geom size=\"0.1\"/>"),
        3,
        "empty",
    );
    rejects(
        &with_body("<joint limited=\"true\"/><geom size=\"0.1\"/>"),
        3,
        "no range",
    );
    rejects(
        &with_body("<joint axis=\"0 0 0\"/><geom size=\"0.1\"/>"),
        3,
        "zero length",
    );
    rejects(
        &with_body("<joint class=\"nope\"/><geom size=\"0.1\"/>"),
        3,
        "not defined",
    );
    rejects(
        &with_body("<joint name=\"a\"/><joint name=\"a\"/><geom size=\"0.1\"/>"),
        3,
        "two joints called \"a\"",
    );
    rejects(
        &with_body("<inertial diaginertia=\"1 1 1\"/>"),
        3,
        "needs a mass",
    );
    rejects(
        &with_body("<inertial mass=\"1\" fullinertia=\"1 1 1 2 0 0\"/>"),
        3,
        "not positive definite",
    );
    rejects(
        &with_body("<inertial mass=\"1\" diaginertia=\"1 1 5\"/>"),
        3,
        "triangle",
    );
    rejects(&with_body("<freejoint/>"), 3, "<freejoint>");
    rejects(&with_body("<camera/>"), 3, "<camera>");
    rejects(
        "<mujoco>\n<option integrator=\"RK4\"/>\n</mujoco>",
        2,
        "Euler",
    );
    rejects(
        "<mujoco>\n<option timestep=\"0\"/>\n</mujoco>",
        2,
        "positive",
    );
    rejects(
        "<mujoco>\n<option><flag energy=\"enable\"/></option>\n</mujoco>",
        2,
        "'energy'",
    );
    rejects(
        "<mujoco>\n<compiler angle=\"gradian\"/>\n</mujoco>",
        2,
        "degree, radian",
    );
    rejects(
        "<mujoco>\n<custom><numeric name=\"x\" data=\"1\"/></custom>\n</mujoco>",
        2,
        "means nothing",
    );
    rejects(
        "<mujoco><worldbody><body><joint name=\"j\"/><geom size=\"0.1\"/></body></worldbody>\n<actuator>\n<motor joint=\"elbow\"/>\n</actuator></mujoco>",
        3,
        "names joint \"elbow\", which the model does not have (joints: j)",
    );
    rejects(
        "<mujoco><worldbody><body><joint name=\"j\"/><geom size=\"0.1\"/></body></worldbody>\n<actuator>\n<position joint=\"j\"/>\n</actuator></mujoco>",
        3,
        "<motor>",
    );
    rejects(
        "<mujoco><worldbody><body><joint name=\"j\"/><geom size=\"0.1\"/></body></worldbody>\n<actuator>\n<motor joint=\"j\" ctrlrange=\"1 -1\"/>\n</actuator></mujoco>",
        3,
        "ctrlrange [1, -1] is empty",
    );
    let deep = format!(
        "<mujoco><worldbody>{}{}</worldbody></mujoco>",
        "<body>".repeat(100),
        "</body>".repeat(100)
    );
    rejects(&deep, 1, "nested more than 64");
}

#[test]
fn defaults_come_from_the_class_line() {
    // A bad value inherited from a default class is reported where the class wrote it.
    let xml = "<mujoco>\n<default>\n<geom density=\"lots\"/>\n</default>\n<worldbody><body><geom size=\"0.1\"/></body></worldbody></mujoco>";
    rejects(xml, 3, "\"lots\" is not a number");
}

#[test]
fn a_joint_that_moves_nothing_is_a_clear_error() {
    let xml = "<mujoco><worldbody><body><joint name=\"idle\"/></body></worldbody></mujoco>";
    match load_str(xml, Path::new("m.xml")) {
        Err(Error::Model(message)) => assert!(message.contains("idle"), "{message}"),
        other => panic!("expected a model error naming the joint, got {other:?}"),
    }
}

#[test]
fn a_huge_file_is_refused_before_parsing() {
    let xml = format!("<mujoco><!-- {} --></mujoco>", "x".repeat(17 << 20));
    assert!(matches!(
        load_str(&xml, Path::new("big.xml")),
        Err(Error::Mjcf { .. })
    ));
}

/// Hostile values to splice into attribute values.
const HOSTILE: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e999",
    "-1e999",
    "1e308",
    "-0",
    "0",
    "",
    "1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18",
    "0x10",
    "1,2",
    "\u{0}",
    "&amp;",
    "<",
    "\"",
    "1e-320",
    "-1",
    "99999999999999999999999",
    "true",
    "auto",
];

/// Mutations: byte deletions, insertions of hostile tokens, duplicated
/// segments, and attribute values replaced.
fn mutate(base: &str, ops: &[(u8, usize, usize, usize)]) -> String {
    let mut s: Vec<u8> = base.as_bytes().to_vec();
    for &(kind, a, b, c) in ops {
        if s.is_empty() {
            break;
        }
        let i = a % s.len();
        match kind % 5 {
            0 => {
                let j = (i + 1 + b % 16).min(s.len());
                s.drain(i..j);
            }
            1 => {
                let tok = HOSTILE[b % HOSTILE.len()].as_bytes();
                s.splice(i..i, tok.iter().copied());
            }
            2 => {
                let j = (i + b % 400).min(s.len());
                let seg: Vec<u8> = s[i..j].to_vec();
                let at = c % s.len();
                s.splice(at..at, seg);
            }
            3 => {
                // Replace the value of the attribute after position i.
                if let Some(q) = s[i..].iter().position(|&ch| ch == b'"') {
                    let start = i + q + 1;
                    if let Some(len) = s[start..].iter().position(|&ch| ch == b'"') {
                        let tok = HOSTILE[b % HOSTILE.len()].as_bytes();
                        s.splice(start..start + len, tok.iter().copied());
                    }
                }
            }
            _ => s[i] = (b % 128) as u8,
        }
    }
    String::from_utf8_lossy(&s).into_owned()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_mjcf_never_panics_or_hangs(
        which in 0usize..2,
        ops in prop::collection::vec((any::<u8>(), any::<usize>(), any::<usize>(), any::<usize>()), 1..6),
    ) {
        let base = if which == 0 { ACTOR } else { CHAIN };
        let text = mutate(base, &ops);
        let started = Instant::now();
        let result = std::panic::catch_unwind(|| load_str(&text, Path::new("fuzz.xml")));
        prop_assert!(started.elapsed() < Duration::from_secs(2), "took {:?}", started.elapsed());
        match result {
            Err(_) => prop_assert!(false, "the loader panicked on:\n{text}"),
            Ok(Ok(model)) => {
                // Whatever loads must be simulable or fail cleanly.
                let mut d = bodygen::dynamics::Data::new(&model);
                for _ in 0..5 {
                    if bodygen::dynamics::step(&model, &mut d).is_err() { break; }
                }
            }
            Ok(Err(Error::Mjcf { line, message, .. })) => prop_assert!(line >= 1 && !message.is_empty()),
            Ok(Err(Error::Model(message))) => prop_assert!(!message.is_empty()),
            Ok(Err(other)) => prop_assert!(false, "unexpected error kind: {other}"),
        }
    }
}
