//! Property tests of the scenario parser and `--set` overrides (issue 6,
//! robustness): arbitrary text, mutated scenario files and arbitrary
//! overrides give an error or a scenario — never a panic — and every error
//! says where it is.

use mauv::scenario::{rontree, Scenario, Source};
use proptest::prelude::*;

const NETWORK_BASICS: &str = include_str!("../experiments/network_basics.ron");
const MODEM: &str = include_str!("../models/modem_4096.ron");

/// network_basics.ron with its include pasted in (no file system needed).
fn base() -> String {
    NETWORK_BASICS.replace("include(\"../models/modem_4096.ron\")", MODEM.trim())
}

/// Parse and validate; the error (if any) must be located.
fn check(text: &str, sets: &[String]) -> Result<(), String> {
    let mut src = Source::from_text("t.ron", text).map_err(|e| e.to_string())?;
    for s in sets {
        src.apply_set(s).map_err(|e| e.to_string())?;
    }
    let scn: Scenario = src.deserialize().map_err(|e| e.to_string())?;
    scn.validate().map_err(|e| src.field_error(&e).to_string())?;
    Ok(())
}

fn located(msg: &str) -> bool {
    msg.starts_with("t.ron") || msg.starts_with("--set")
}

/// Characters RON is made of, so mutations stay near the grammar.
fn ron_char() -> impl Strategy<Value = char> {
    prop_oneof![
        Just('('),
        Just(')'),
        Just('['),
        Just(']'),
        Just('{'),
        Just('}'),
        Just(','),
        Just(':'),
        Just('"'),
        Just('/'),
        Just('*'),
        Just('-'),
        Just('.'),
        Just('e'),
        Just(' '),
        Just('\n'),
        Just('0'),
        Just('9'),
        Just('a'),
        Just('_'),
        Just('#'),
        Just('r'),
        Just('\\'),
        Just('\''),
    ]
}

#[derive(Debug, Clone)]
enum Edit {
    Insert(usize, char),
    Delete(usize),
    Replace(usize, char),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), ron_char()).prop_map(|(i, c)| Edit::Insert(i, c)),
        any::<usize>().prop_map(Edit::Delete),
        (any::<usize>(), ron_char()).prop_map(|(i, c)| Edit::Replace(i, c)),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut v: Vec<char> = text.chars().collect();
    for e in edits {
        if v.is_empty() {
            break;
        }
        match *e {
            Edit::Insert(i, c) => v.insert(i % (v.len() + 1), c),
            Edit::Delete(i) => {
                v.remove(i % v.len());
            }
            Edit::Replace(i, c) => {
                let n = v.len();
                v[i % n] = c;
            }
        }
    }
    v.into_iter().collect()
}

#[test]
fn the_unmutated_base_is_valid() {
    check(&base(), &[]).unwrap();
}

/// Cases per property: the CI default, or `MAUV_FUZZ_CASES` for a longer
/// campaign (e.g. `MAUV_FUZZ_CASES=200000 cargo test --release --test ...`).
fn cases(default: u32) -> u32 {
    std::env::var("MAUV_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(600)))]

    #[test]
    fn mutated_scenarios_fail_cleanly(edits in proptest::collection::vec(edit(), 1..6)) {
        let text = apply(&base(), &edits);
        if let Err(msg) = check(&text, &[]) {
            prop_assert!(located(&msg), "unlocated error: {msg}");
        }
    }

    #[test]
    fn arbitrary_text_never_panics(s in "\\PC{0,200}") {
        let _ = rontree::parse(&s);
        if let Err(msg) = check(&s, &[]) {
            prop_assert!(located(&msg), "unlocated error: {msg}");
        }
    }

    #[test]
    fn arbitrary_overrides_never_panic(
        path in "[a-z_]{1,12}(\\.[a-z_]{1,12}|\\[[0-9]{1,2}\\]){0,3}",
        value in prop_oneof![
            Just("1.0".to_string()), Just("-3".to_string()), Just("\"x\"".to_string()),
            Just("(a: 1)".to_string()), Just("[1, 2]".to_string()), Just("aloha".to_string()),
            "\\PC{0,12}",
        ],
    ) {
        let set = vec![format!("{path}={value}")];
        if let Err(msg) = check(&base(), &set) {
            prop_assert!(located(&msg), "unlocated error: {msg}");
        }
    }

    #[test]
    fn real_paths_with_junk_values_fail_cleanly(
        which in 0usize..8,
        value in "\\PC{0,10}",
    ) {
        let paths = ["seed", "duration_s", "mac.kind", "traffic.rate_hz", "nodes[2].position_m",
                     "modem.power_levels_w", "channel.spreading_k", "output.bin_s"];
        let set = vec![format!("{}={value}", paths[which])];
        if let Err(msg) = check(&base(), &set) {
            prop_assert!(located(&msg), "unlocated error: {msg}");
        }
    }
}
