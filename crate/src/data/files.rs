//! An in-memory map of relative file paths to bytes: the one input of every importer. The web page fills
//! it from a dropped folder or zip; native code fills it from a directory walk.

use super::DataError;
use std::collections::BTreeMap;

/// Files by relative path, `/`-separated, without a leading `./` or `/`.
#[derive(Clone, Debug, Default)]
pub struct FileMap {
    /// A name for messages: the folder or archive the files came from.
    pub origin: String,
    files: BTreeMap<String, Vec<u8>>,
}

impl FileMap {
    /// An empty map; `origin` names where the files come from, for error messages.
    pub fn new(origin: impl Into<String>) -> Self {
        Self { origin: origin.into(), files: BTreeMap::new() }
    }

    /// Adds a file; `path` may use `\` or `/` and may start with `./` or `/`.
    pub fn insert(&mut self, path: &str, bytes: Vec<u8>) {
        self.files.insert(normalize(path), bytes);
    }

    /// The bytes of a file, if present.
    pub fn get(&self, path: &str) -> Option<&[u8]> {
        self.files.get(&normalize(path)).map(Vec::as_slice)
    }

    /// The bytes of a file, or an error naming it.
    pub fn require(&self, path: &str) -> Result<&[u8], DataError> {
        self.get(path).ok_or_else(|| DataError::MissingFile { file: self.display(path) })
    }

    /// Whether any file lies under the folder `dir`.
    pub fn has_dir(&self, dir: &str) -> bool {
        let prefix = format!("{}/", normalize(dir));
        self.files.range(prefix.clone()..).next().is_some_and(|(k, _)| k.starts_with(&prefix))
    }

    /// All paths, sorted.
    pub fn paths(&self) -> impl Iterator<Item = &str> {
        self.files.keys().map(String::as_str)
    }

    /// Number of files.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// Whether the map holds no file.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// A path as messages show it: the origin joined with the relative path.
    pub fn display(&self, path: &str) -> String {
        let path = normalize(path);
        match (self.origin.is_empty(), path.is_empty()) {
            (true, _) => path,
            (false, true) => self.origin.clone(),
            (false, false) => format!("{}/{}", self.origin.trim_end_matches('/'), path),
        }
    }

    /// Reads every file under `dir` (recursively) into a map whose origin is `dir`. Symbolic links to
    /// files are read; links to folders are not followed (no cycles).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn from_dir(dir: &std::path::Path) -> Result<Self, DataError> {
        let mut map = Self::new(dir.display().to_string());
        let mut pending = vec![dir.to_path_buf()];
        let io = |p: &std::path::Path, e: std::io::Error| DataError::Io {
            file: p.display().to_string(),
            reason: e.to_string(),
        };
        while let Some(folder) = pending.pop() {
            for entry in std::fs::read_dir(&folder).map_err(|e| io(&folder, e))? {
                let entry = entry.map_err(|e| io(&folder, e))?;
                let path = entry.path();
                let kind = entry.file_type().map_err(|e| io(&path, e))?;
                if kind.is_dir() {
                    pending.push(path);
                } else if kind.is_symlink() && path.is_dir() {
                    continue;
                } else if let Ok(relative) = path.strip_prefix(dir) {
                    let bytes = std::fs::read(&path).map_err(|e| io(&path, e))?;
                    map.insert(&relative.to_string_lossy(), bytes);
                }
            }
        }
        Ok(map)
    }
}

fn normalize(path: &str) -> String {
    let path = path.replace('\\', "/");
    let mut parts: Vec<&str> = Vec::new();
    for part in path.split('/') {
        match part {
            "" | "." => {}
            ".." => {
                parts.pop();
            }
            p => parts.push(p),
        }
    }
    parts.join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_normalized() {
        let mut m = FileMap::new("drop");
        m.insert("./a\\b/c.png", vec![1]);
        assert_eq!(m.get("a/b/c.png"), Some(&[1u8][..]));
        assert_eq!(m.get("/a/./b/c.png"), Some(&[1u8][..]));
        assert!(m.has_dir("a/b") && m.has_dir("a") && !m.has_dir("a/b/c.png") && !m.has_dir("x"));
        assert_eq!(m.display("a/b"), "drop/a/b");
        let err = m.require("a/missing.png").unwrap_err();
        assert_eq!(err.to_string(), "drop/a/missing.png: missing");
    }
}
