//! Where the project's files are: robots, scenes, the Python environment and the sim package.
//!
//! The root is `$GAITGAP_HOME` if set, else the checkout the running binary sits in (the first ancestor of the
//! executable holding `robots/` and `python_bridge/`), else the checkout it was built from. The interpreter is
//! `$GAITGAP_PYTHON` if set, else `<root>/.venv/bin/python` (created by `./gaitgap setup`).

use std::path::{Path, PathBuf};

/// Resolved project locations.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProjectPaths {
    /// Checkout root.
    pub root: PathBuf,
    /// Python interpreter of the project environment.
    pub python: PathBuf,
}

fn is_checkout(dir: &Path) -> bool {
    dir.join("robots").is_dir() && dir.join("python_bridge").is_dir()
}

fn checkout_of_executable() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    exe.ancestors()
        .skip(1)
        .find(|dir| is_checkout(dir))
        .map(Path::to_path_buf)
}

impl ProjectPaths {
    /// Locations from the environment, falling back to the build checkout.
    pub fn discover() -> ProjectPaths {
        let root = std::env::var_os("GAITGAP_HOME")
            .map(PathBuf::from)
            .or_else(checkout_of_executable)
            .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")));
        let python = std::env::var_os("GAITGAP_PYTHON")
            .map(PathBuf::from)
            .unwrap_or_else(|| root.join(".venv/bin/python"));
        ProjectPaths { root, python }
    }

    /// `robots/`.
    pub fn robots_dir(&self) -> PathBuf {
        self.root.join("robots")
    }

    /// `scenes/`.
    pub fn scenes_dir(&self) -> PathBuf {
        self.root.join("scenes")
    }

    /// Folder holding the `gaitgap_sim` package.
    pub fn sim_package_dir(&self) -> PathBuf {
        self.root.join("python_bridge")
    }

    /// A scene given by name (`flat` → `scenes/flat/scene.xml`) or by path to an MJCF file.
    pub fn scene(&self, name_or_path: &str) -> PathBuf {
        let as_path = Path::new(name_or_path);
        if name_or_path.ends_with(".xml") || as_path.components().count() > 1 {
            return as_path.to_path_buf();
        }
        self.scenes_dir().join(name_or_path).join("scene.xml")
    }
}
