//! Reading a scenario file without trusting it: a regular file only (a FIFO, a device
//! or a directory is refused before it is opened), at most a given size (read through
//! a bounded reader, whatever the file says its size is), and UTF-8, else the error
//! says where the first bad byte is.

use super::places::{position, scan_key};
use super::ScenarioError;
use std::io::Read;
use std::path::Path;

/// What a file is, for an error that refuses it.
fn kind(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// The text of the scenario file at `path`, of at most `max_bytes` bytes.
pub fn read(path: &Path, max_bytes: u64) -> Result<String, ScenarioError> {
    let file = path.display().to_string();
    let fail = |reason: String| ScenarioError::of_file(&file, reason);
    let too_large = |n: String| {
        fail(format!(
            "the file is {n} bytes, more than the limit of {max_bytes} (--max-scenario-bytes)"
        ))
    };
    let refuse = |t: std::fs::FileType| fail(format!("is {}, not a regular file", kind(t)));
    // Follows symbolic links: a link to a regular file is read.
    let meta = std::fs::metadata(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    if !meta.is_file() {
        return Err(refuse(meta.file_type()));
    }
    if meta.len() > max_bytes {
        return Err(too_large(meta.len().to_string()));
    }
    let f = std::fs::File::open(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    // The path may have changed between the two looks: check what was opened.
    let opened = f
        .metadata()
        .map_err(|e| fail(format!("cannot read: {e}")))?;
    if !opened.is_file() {
        return Err(refuse(opened.file_type()));
    }
    let mut bytes = Vec::new();
    f.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| fail(format!("cannot read: {e}")))?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_large(format!("more than {max_bytes}")));
    }
    String::from_utf8(bytes).map_err(|e| not_utf8(&file, e))
}

/// The error of a file that is not UTF-8: at its first invalid byte.
fn not_utf8(file: &str, e: std::string::FromUtf8Error) -> ScenarioError {
    let at = e.utf8_error().valid_up_to();
    let bytes = e.as_bytes();
    let valid = std::str::from_utf8(&bytes[..at]).unwrap_or_default();
    let (line, column) = position(valid, at);
    ScenarioError {
        file: file.to_string(),
        key: scan_key(valid, at).unwrap_or_default(),
        line: Some(line),
        column: Some(column),
        reason: format!(
            "not UTF-8 text: byte 0x{:02x} at byte offset {at}",
            bytes[at]
        ),
    }
}
