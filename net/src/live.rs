//! The payloads of a run's live keys (docs/protocol.md, "Live input and state"; the keys
//! are built in `proto::keys`): small JSON documents that any zenoh client in any
//! language writes and reads, apart from the lockstep's bincode envelopes.
//!
//! - `agritrain/run/<name>/input/steering`: `{"run": "<id>", "angle": <rad>}`, the
//!   steering value (ψ, or θ of an articulated tractor) a live run holds from the next
//!   step boundary on.
//! - `agritrain/run/<name>/state`: `{"run": "<id>", "row": <n>, "values": {<column>:
//!   <value>, …}}`, every output row with the columns of `timeseries.csv` by name.

use serde::Deserialize;

/// What is wrong with a name for the live keys, if anything: one key chunk of letters,
/// digits, `.`, `_` and `-` (no `/` and none of zenoh's wildcards).
pub fn check_name(name: &str) -> Result<(), String> {
    let ok = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-');
    if name.is_empty() || name.len() > 100 || !name.chars().all(ok) {
        return Err(format!(
            "{name:?} cannot name the live keys: 1 to 100 letters, digits, '.', '_' or '-'"
        ));
    }
    Ok(())
}

/// Why a live input was rejected: a fixed set, counted by kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Rejected {
    /// Not a JSON document `{"run": "…", "angle": …}`.
    Malformed,
    /// A NaN or infinite angle.
    NotFinite,
    /// Another run's id (or none).
    OtherRun,
    /// |angle| at or past the scenario's limit (60° for ψ, 45° for θ).
    OutOfRange,
}

impl Rejected {
    pub const ALL: [Rejected; 4] = [
        Rejected::Malformed,
        Rejected::NotFinite,
        Rejected::OtherRun,
        Rejected::OutOfRange,
    ];

    /// Its name in warnings and summary.json.
    pub fn name(self) -> &'static str {
        match self {
            Rejected::Malformed => "malformed",
            Rejected::NotFinite => "not-finite",
            Rejected::OtherRun => "other-run",
            Rejected::OutOfRange => "out-of-range",
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Input {
    run: String,
    angle: f64,
}

/// The largest live input document [bytes]; a longer one is malformed, unread.
pub const MAX_INPUT_BYTES: usize = 4096;

/// The angle of a live input for run `run` whose magnitude must stay below `limit`
/// [rad], or why it is rejected. Python's `json.dumps` writes NaN and infinity as the
/// bare words `NaN` and `Infinity`, which are not JSON: a document that is an input but
/// for such a bare word as its angle counts as not finite; any other, the word in a
/// string included, is malformed. The angle is read correctly rounded (serde_json's
/// `float_roundtrip`), so a limit is a limit to the last bit.
pub fn decode_input(bytes: &[u8], run: &str, limit: f64) -> Result<f64, Rejected> {
    if bytes.len() > MAX_INPUT_BYTES {
        return Err(Rejected::Malformed);
    }
    let input: Input = match serde_json::from_slice(bytes) {
        Ok(i) => i,
        Err(_) => {
            let text = String::from_utf8_lossy(bytes);
            let zeroed = zero_bare_non_finite(&text);
            let an_input = zeroed.is_some_and(|t| serde_json::from_str::<Input>(&t).is_ok());
            return Err(if an_input {
                Rejected::NotFinite
            } else {
                Rejected::Malformed
            });
        }
    };
    if input.run != run {
        return Err(Rejected::OtherRun);
    }
    if !input.angle.is_finite() {
        return Err(Rejected::NotFinite);
    }
    if input.angle.abs() >= limit {
        return Err(Rejected::OutOfRange);
    }
    Ok(input.angle)
}

/// `text` with every bare `NaN`, `Infinity` and `-Infinity` outside a string replaced by
/// `0`, or `None` if it holds none.
fn zero_bare_non_finite(text: &str) -> Option<String> {
    let (mut out, mut found, mut in_string, mut escaped) = (String::new(), false, false, false);
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if in_string {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_string = false,
                _ => {}
            }
        } else if c == '"' {
            in_string = true;
        } else if let Some(word) = ["-Infinity", "Infinity", "NaN"]
            .into_iter()
            .find(|w| rest.starts_with(w))
        {
            out.push('0');
            rest = &rest[word.len()..];
            found = true;
            continue;
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    found.then_some(out)
}

/// A live input as a client writes it.
pub fn encode_input(run: &str, angle: f64) -> Vec<u8> {
    serde_json::json!({ "run": run, "angle": angle })
        .to_string()
        .into_bytes()
}

/// Output row `row` of run `run`: each column's value by name (a non-finite value as
/// `null`). Floats are written in their shortest form that reads back to the same f64.
pub fn encode_state(run: &str, row: u64, names: &[String], values: &[f64]) -> Vec<u8> {
    let values: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .zip(values)
        .map(|(n, v)| (n.clone(), serde_json::json!(v)))
        .collect();
    serde_json::json!({ "run": run, "row": row, "values": values })
        .to_string()
        .into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_are_checked_and_rejections_named() {
        let limit = dynamics::SteerInput::Psi.limit();
        assert_eq!(
            decode_input(&encode_input("ab", 0.25), "ab", limit),
            Ok(0.25)
        );
        assert_eq!(
            decode_input(&encode_input("ab", 0.25), "cd", limit),
            Err(Rejected::OtherRun)
        );
        assert_eq!(
            decode_input(&encode_input("ab", 1.1), "ab", limit),
            Err(Rejected::OutOfRange)
        );
        let nan = br#"{"run": "ab", "angle": NaN}"#;
        assert_eq!(decode_input(nan, "ab", limit), Err(Rejected::NotFinite));
        let inf = br#"{"run": "ab", "angle": -Infinity}"#;
        assert_eq!(decode_input(inf, "ab", limit), Err(Rejected::NotFinite));
        // At the limit exactly: π/3 as Python writes it (math.pi / 3), its negative, and
        // π/3 to many digits (read correctly rounded: the double above); |ψ| ≥ 60° is
        // refused everywhere.
        for text in [
            br#"{"run": "ab", "angle": 1.0471975511965976}"#.as_slice(),
            br#"{"run": "ab", "angle": -1.0471975511965976}"#,
            br#"{"run": "ab", "angle": 1.04719755119659774615421446109316762806572313312503527365831486410260546876206966620934494178070568932738269550442743554903128153344}"#,
        ] {
            assert_eq!(decode_input(text, "ab", limit), Err(Rejected::OutOfRange));
        }
        let below = f64::from_bits(limit.to_bits() - 1);
        assert_eq!(
            decode_input(&encode_input("ab", below), "ab", limit),
            Ok(below)
        );
        // The word NaN in a string is not a bare NaN: malformed, as is a huge document.
        for bad in [
            br#"{"run": "ab", "angle": "NaN"}"#.to_vec(),
            br#"{"run": "NaN", "angle": NaN, "x": 1}"#.to_vec(),
            format!(
                r#"{{"run": "ab", "angle": 0.1, "pad": "{}"}}"#,
                "x".repeat(MAX_INPUT_BYTES)
            )
            .into_bytes(),
        ] {
            assert_eq!(decode_input(&bad, "ab", limit), Err(Rejected::Malformed));
        }
        for bad in [
            &b"\xff\x00garbage"[..],
            b"{}",
            br#"{"run":"ab"}"#,
            br#"{"run":"ab","angle":"0.1"}"#,
        ] {
            assert_eq!(decode_input(bad, "ab", limit), Err(Rejected::Malformed));
        }
        assert!(check_name("harmonic-steer").is_ok());
        assert!(check_name("a/b").is_err() && check_name("*").is_err() && check_name("").is_err());
    }

    #[test]
    fn state_reads_back_bit_for_bit() {
        let names = vec!["time".to_string(), "tractor.y".to_string()];
        let values = [0.1 + 0.2, -1.0e-300];
        let bytes = encode_state("ab", 7, &names, &values);
        let v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(v["run"], "ab");
        assert_eq!(v["row"], 7);
        // The shortest text of each value, which a correctly rounding reader (Python's
        // float, Rust's str::parse) turns back into the same bits.
        let text = String::from_utf8(bytes).unwrap();
        for (n, x) in names.iter().zip(values) {
            let shown = format!("\"{n}\":{x:?}");
            assert!(text.contains(&shown), "{shown} in {text}");
            assert_eq!(
                format!("{x:?}").parse::<f64>().unwrap().to_bits(),
                x.to_bits()
            );
        }
    }
}
