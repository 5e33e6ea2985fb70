//! Reading a user's file: a regular file of bounded size, and nothing else. A FIFO, device,
//! socket or directory is refused before it is opened (a FIFO would block `open` until a
//! writer appears); the open itself does not block, and the opened file is checked again, so a
//! path swapped for a FIFO in between cannot hang the read either.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use super::validate::check;
use super::{Scenario, ScenarioError};

/// Why a file was not read.
#[derive(Debug)]
pub(crate) enum FileError {
    /// No such file (or a dangling link).
    NotFound(std::io::Error),
    /// Some other I/O failure (permissions, ...).
    Io(std::io::Error),
    /// Not a regular file; names what it is.
    NotRegular(&'static str),
    /// Larger than the bound (bytes).
    TooLarge(u64),
}

impl std::fmt::Display for FileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FileError::NotFound(e) | FileError::Io(e) => write!(f, "{e}"),
            FileError::NotRegular(kind) => write!(f, "not a regular file but {kind}"),
            FileError::TooLarge(max) => write!(f, "larger than {max} bytes"),
        }
    }
}

fn kind_of(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_block_device() || t.is_char_device() {
            return "a device";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a file"
    }
}

fn io(e: std::io::Error) -> FileError {
    if e.kind() == std::io::ErrorKind::NotFound {
        FileError::NotFound(e)
    } else {
        FileError::Io(e)
    }
}

#[cfg(unix)]
fn open(path: &Path) -> std::io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

#[cfg(not(unix))]
fn open(path: &Path) -> std::io::Result<File> {
    File::open(path)
}

/// The bytes of the regular file at `path`, at most `max` of them.
pub(crate) fn read_regular(path: &Path, max: u64) -> Result<Vec<u8>, FileError> {
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(FileError::NotRegular(kind_of(meta.file_type())));
    }
    if meta.len() > max {
        return Err(FileError::TooLarge(max));
    }
    let file = open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(FileError::NotRegular(kind_of(meta.file_type())));
    }
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(meta.len().min(max) as usize)
        .map_err(|e| FileError::Io(std::io::Error::other(e)))?;
    file.take(max + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(FileError::TooLarge(max));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_regular_file_is_read_and_a_directory_refused() {
        let dir = std::env::temp_dir().join(format!("searoom-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("a.json");
        std::fs::write(&f, b"{}").unwrap();
        assert_eq!(read_regular(&f, 16).unwrap(), b"{}");
        assert!(matches!(read_regular(&f, 1), Err(FileError::TooLarge(1))));
        assert!(matches!(
            read_regular(&dir, 16),
            Err(FileError::NotRegular("a directory"))
        ));
        assert!(matches!(
            read_regular(&dir.join("missing.json"), 16),
            Err(FileError::NotFound(_))
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let dir = std::env::temp_dir().join(format!("searoom-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("f.json");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        assert!(made.unwrap().success());
        assert!(matches!(
            read_regular(&fifo, 16),
            Err(FileError::NotRegular("a FIFO"))
        ));
        // The open of the fallback path does not block either.
        assert!(open(&fifo).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// Largest scenario file [`load_scenario_file`] reads (bytes).
pub const MAX_FILE_BYTES: u64 = 16 << 20;

impl Scenario {
    /// Parses and validates a JSON scenario.
    pub fn from_json_str(text: &str) -> Result<Self, ScenarioError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if !text.trim_start().is_empty() && !text.trim_start().starts_with('{') {
            return Err(ScenarioError::new(
                "",
                "JSON: a scenario is an object, `{...}`",
            ));
        }
        let de = &mut serde_json::Deserializer::from_str(text);
        let scenario: Scenario = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
            let inner = e.inner();
            let reason = if inner.is_syntax() || inner.is_eof() {
                format!("JSON: {inner}")
            } else {
                inner.to_string()
            };
            parse_error(e.path(), reason)
        })?;
        // Nothing but whitespace may follow the document.
        de.end()
            .map_err(|e| ScenarioError::new("", format!("JSON: {e}")))?;
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| ScenarioError::new("", format!("JSON: {e}")))?;
        reject_positional(&value, "")?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Parses and validates a TOML scenario.
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let de = toml::Deserializer::parse(text)
            .map_err(|e| ScenarioError::new("", format!("TOML: {}", e.message())))?;
        let scenario: Scenario = serde_path_to_error::deserialize(de)
            .map_err(|e| parse_error(e.path(), e.inner().message().to_string()))?;
        let table: toml::Table = toml::from_str(text)
            .map_err(|e| ScenarioError::new("", format!("TOML: {}", e.message())))?;
        let value = serde_json::to_value(&table)
            .map_err(|e| ScenarioError::new("", format!("TOML: {e}")))?;
        reject_positional(&value, "")?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Pretty JSON.
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scenario always serialises to JSON")
    }

    /// TOML.
    pub fn to_toml_string(&self) -> Result<String, ScenarioError> {
        toml::to_string(self).map_err(|e| ScenarioError::new("", format!("TOML: {e}")))
    }

    /// Reads a scenario file; the same as [`load_scenario_file`].
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        load_scenario_file(path)
    }
}

/// Keys whose values are structs in the schema (objects, or null where optional).
const STRUCT_KEYS: &[&str] = &[
    "own_ship",
    "ship",
    "custom",
    "behaviour",
    "disturbances",
    "current",
    "variation",
    "wind",
    "sensor",
    "colreg",
    "bounds",
];

/// serde also reads a struct from an array of its fields in order (and an empty array as a
/// struct of defaults); the schema has objects only, so such arrays are rejected by name.
fn reject_positional(value: &serde_json::Value, path: &str) -> Result<(), ScenarioError> {
    use serde_json::Value;
    let join = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                let here = join(k);
                if let Value::Array(items) = v {
                    check(
                        || here.clone(),
                        !STRUCT_KEYS.contains(&k.as_str()),
                        "must be an object (table), not an array",
                    )?;
                    if k == "targets" || k == "obstacles" {
                        for (i, item) in items.iter().enumerate() {
                            check(
                                || format!("{here}[{i}]"),
                                item.is_object(),
                                "must be an object (table)",
                            )?;
                        }
                    }
                }
                reject_positional(v, &here)?;
            }
            Ok(())
        }
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                reject_positional(item, &format!("{path}[{i}]"))?;
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// A deserialisation error at serde_path_to_error's `path`. serde reports a missing or
/// repeated field at the struct holding it; the path then names the field itself.
fn parse_error(path: &serde_path_to_error::Path, reason: String) -> ScenarioError {
    let mut path = path.to_string().trim_start_matches('.').to_string();
    for (prefix, what) in [
        ("missing field `", "required field missing"),
        ("duplicate field `", "given twice"),
    ] {
        if let Some(rest) = reason.strip_prefix(prefix)
            && let Some((field, tail)) = rest.split_once('`')
        {
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(field);
            return ScenarioError::new(path, format!("{what}{tail}"));
        }
    }
    ScenarioError::new(path, reason)
}

/// What a scenario file holds. [`detect_format`] is the one place file kinds are told apart
/// and [`load_scenario_file`] the one place each is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileFormat {
    /// A searoom scenario in JSON.
    ScenarioJson,
    /// A searoom scenario in TOML.
    ScenarioToml,
    /// A DNV trafficgen / maritime-schema traffic situation (JSON with `ownShip` at the root),
    /// converted by [`crate::scenario::trafficgen::as_scenario::scenario_from_situation`].
    TrafficSituation,
}

/// The format a file name's extension names (`.json`, `.toml`, any case).
fn format_of_extension(path: &Path) -> Option<FileFormat> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "json" => Some(FileFormat::ScenarioJson),
        "toml" => Some(FileFormat::ScenarioToml),
        _ => None,
    }
}

/// The format of a scenario file: from its extension (`.json`, `.toml`, any case), or, for
/// any other name, from its text: JSON when it starts with `{`, else TOML. A JSON file whose
/// root object has an `ownShip` key is a trafficgen situation.
pub fn detect_format(path: &Path, text: &str) -> FileFormat {
    let body = text.trim_start_matches('\u{feff}').trim_start();
    let format = format_of_extension(path).unwrap_or(if body.starts_with('{') {
        FileFormat::ScenarioJson
    } else {
        FileFormat::ScenarioToml
    });
    if format == FileFormat::ScenarioJson
        && serde_json::from_str::<serde_json::Value>(body)
            .is_ok_and(|v| crate::scenario::trafficgen::is_traffic_situation(&v))
    {
        return FileFormat::TrafficSituation;
    }
    format
}

/// Reads a scenario file (JSON or TOML, see [`detect_format`]) of at most
/// [`MAX_FILE_BYTES`], parses and validates it. Every reader of scenario files goes through
/// here. Reading never executes anything.
pub fn load_scenario_file(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
    let path = path.as_ref();
    let bytes = crate::scenario::file::read_regular(path, MAX_FILE_BYTES)
        .map_err(|e| ScenarioError::file(path, e))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        ScenarioError::new("", format!("{} is not UTF-8 text: {e}", path.display()))
    })?;
    match detect_format(path, &text) {
        FileFormat::ScenarioJson => Scenario::from_json_str(&text),
        FileFormat::ScenarioToml => Scenario::from_toml_str(&text),
        FileFormat::TrafficSituation => {
            let situation = crate::scenario::trafficgen::TrafficSituation::from_json_str(&text)
                .map_err(|e| match e {
                    crate::scenario::trafficgen::ImportError::Invalid { field, reason } => {
                        ScenarioError::new(field, reason)
                    }
                    other => ScenarioError::new("", other.to_string()),
                })?;
            let stem = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("situation");
            crate::scenario::trafficgen::as_scenario::scenario_from_situation(&situation, stem)
        }
    }
}

/// Writes a scenario file, TOML for a `.toml` name and JSON otherwise.
pub fn save_scenario_file(
    path: impl AsRef<Path>,
    scenario: &Scenario,
) -> Result<(), ScenarioError> {
    let path = path.as_ref();
    let text = match format_of_extension(path) {
        Some(FileFormat::ScenarioToml) => scenario.to_toml_string()?,
        Some(FileFormat::ScenarioJson | FileFormat::TrafficSituation) | None => {
            scenario.to_json_string()
        }
    };
    std::fs::write(path, text)
        .map_err(|e| ScenarioError::new("", format!("cannot write {}: {e}", path.display())))
}
