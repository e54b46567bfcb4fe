//! ROS 2 security (SROS2) as rcl and the DDS rmw layers decide it, before any participant exists.
//!
//! The rules, from `rcl/src/rcl/security.c`, `rmw_dds_common/src/security.cpp` and
//! `rmw_fastrtps_shared_cpp/src/rmw_security.cpp` (Jazzy), restated in docs/security.md:
//! - `ROS_SECURITY_ENABLE` turns security on only when it is exactly `true`;
//! - `ROS_SECURITY_STRATEGY` is `Enforce` exactly, or else Permissive;
//! - the enclave is `ROS_SECURITY_ENCLAVE_OVERRIDE` if set and non-empty, else `--enclave`,
//!   else `/`; its directory is `<ROS_SECURITY_KEYSTORE>/enclaves/<enclave without the leading
//!   />`;
//! - the directory must hold the six files of [`ENCLAVE_FILES`];
//! - when the keystore, the directory or a file is missing, Enforce refuses to start and
//!   Permissive runs without security. rcl stays silent there; this node says so (a warning on
//!   stderr and `/rosout`), since an unsecured node on a plant network is worth a line.
//!
//! Files that exist but do not verify (a certificate from another CA, a bad signature) make the
//! participant fail under both strategies, as with rmw_fastrtps: that error comes from RustDDS.

use std::path::{Path, PathBuf};

use thiserror::Error;

use super::args::validate_enclave_name;

/// `ROS_SECURITY_ENABLE`: `true` turns security on.
pub const ENV_ENABLE: &str = "ROS_SECURITY_ENABLE";
/// `ROS_SECURITY_STRATEGY`: `Enforce` or `Permissive`.
pub const ENV_STRATEGY: &str = "ROS_SECURITY_STRATEGY";
/// `ROS_SECURITY_KEYSTORE`: the keystore directory (holding `enclaves/`).
pub const ENV_KEYSTORE: &str = "ROS_SECURITY_KEYSTORE";
/// `ROS_SECURITY_ENCLAVE_OVERRIDE`: an enclave that wins over `--enclave`.
pub const ENV_ENCLAVE_OVERRIDE: &str = "ROS_SECURITY_ENCLAVE_OVERRIDE";

/// The files an enclave directory must hold (`rmw_dds_common::get_security_files`; the
/// PKCS#11 `.p11` variants are not supported by RustDDS's file configuration).
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

/// What happens when the enclave's files are missing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SecurityStrategy {
    /// Refuse to start.
    Enforce,
    /// Start without security.
    Permissive,
}

/// The security variables of one process (each `None` when unset).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SecurityEnv {
    /// `ROS_SECURITY_ENABLE`.
    pub enable: Option<String>,
    /// `ROS_SECURITY_STRATEGY`.
    pub strategy: Option<String>,
    /// `ROS_SECURITY_KEYSTORE`.
    pub keystore: Option<String>,
    /// `ROS_SECURITY_ENCLAVE_OVERRIDE`.
    pub enclave_override: Option<String>,
}

impl SecurityEnv {
    /// Reads the four variables from the process environment.
    pub fn from_process() -> Self {
        let var = |name: &str| std::env::var(name).ok();
        Self {
            enable: var(ENV_ENABLE),
            strategy: var(ENV_STRATEGY),
            keystore: var(ENV_KEYSTORE),
            enclave_override: var(ENV_ENCLAVE_OVERRIDE),
        }
    }
}

/// How the participant is to be built.
#[derive(Debug, Clone, PartialEq)]
pub enum SecurityMode {
    /// Security is not asked for (`ROS_SECURITY_ENABLE` is not `true`).
    Off,
    /// DDS Security with the enclave's files.
    Secured {
        /// The enclave, e.g. `/gearbox/sim`.
        enclave: String,
        /// Its directory in the keystore.
        dir: PathBuf,
        /// The strategy in force.
        strategy: SecurityStrategy,
    },
    /// Asked for, but Permissive and something is missing: no security.
    Unsecured {
        /// The enclave that was looked for.
        enclave: String,
        /// What was missing.
        reason: String,
    },
}

/// The decision and what to tell the user about it.
#[derive(Debug, Clone, PartialEq)]
pub struct SecurityPlan {
    /// How to build the participant.
    pub mode: SecurityMode,
    /// Lines to log as warnings (a variable that is set but not to a value rcl knows; Permissive
    /// running unsecured).
    pub warnings: Vec<String>,
}

impl SecurityPlan {
    /// One line for the log: what the node runs with.
    pub fn summary(&self) -> String {
        match &self.mode {
            SecurityMode::Off => format!("DDS security off ({ENV_ENABLE} is not `true`)"),
            SecurityMode::Secured {
                enclave,
                dir,
                strategy,
            } => format!(
                "DDS security on: enclave `{enclave}` from {} ({ENV_STRATEGY}={strategy:?}): \
                 authentication, access control and encryption as its governance says",
                dir.display()
            ),
            SecurityMode::Unsecured { enclave, reason } => format!(
                "running WITHOUT DDS security ({ENV_STRATEGY}=Permissive): enclave `{enclave}`: \
                 {reason}; any participant on the domain can read and command this node"
            ),
        }
    }
}

/// Why the node may not start with the security asked for.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SecurityError {
    /// `ROS_SECURITY_ENCLAVE_OVERRIDE` holds no valid enclave name.
    #[error("{ENV_ENCLAVE_OVERRIDE} `{name}` is not a valid enclave name: {reason}")]
    BadEnclaveOverride { name: String, reason: String },
    /// Enforce, and no keystore is named.
    #[error(
        "SECURITY ERROR: {ENV_SECURITY_ON} with {ENV_STRATEGY}=Enforce, but {ENV_KEYSTORE} is not \
         set: name the keystore directory (scripts/keystore.sh makes one)"
    )]
    NoKeystore,
    /// Enforce, and the enclave's directory is missing.
    #[error(
        "SECURITY ERROR: directory '{}' does not exist (enclave `{enclave}` in keystore {}, \
         {ENV_STRATEGY}=Enforce)",
        dir.display(),
        keystore.display()
    )]
    MissingEnclave {
        enclave: String,
        keystore: PathBuf,
        dir: PathBuf,
    },
    /// Enforce, and files of the enclave are missing or unreadable.
    #[error(
        "SECURITY ERROR: enclave `{enclave}` ({}) lacks {}: couldn't find all security files \
         ({ENV_STRATEGY}=Enforce)",
        dir.display(),
        missing.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    )]
    MissingFiles {
        enclave: String,
        dir: PathBuf,
        missing: Vec<PathBuf>,
    },
    /// Enforce, and this binary was built without the `security` cargo feature.
    #[error(
        "SECURITY ERROR: {ENV_SECURITY_ON} with {ENV_STRATEGY}=Enforce, but this gearbox_sim \
         was built without the `security` cargo feature"
    )]
    NotBuilt,
    /// RustDDS refused the enclave's files (a certificate or document that does not verify).
    #[error("SECURITY ERROR: DDS security with enclave `{enclave}` ({}) failed: {reason}", dir.display())]
    Participant {
        enclave: String,
        dir: PathBuf,
        reason: String,
    },
}

const ENV_SECURITY_ON: &str = "ROS_SECURITY_ENABLE=true";

fn non_empty(value: &Option<String>) -> Option<&str> {
    value.as_deref().filter(|v| !v.is_empty())
}

/// The enclave directory rcl's `exact_match_lookup` gives: `<keystore>/enclaves` for `/`,
/// else `<keystore>/enclaves/<enclave without its leading />`.
pub fn enclave_dir(keystore: &Path, enclave: &str) -> PathBuf {
    let enclaves = keystore.join("enclaves");
    match enclave.trim_start_matches('/') {
        "" => enclaves,
        relative => enclaves.join(relative),
    }
}

/// The files of [`ENCLAVE_FILES`] that `dir` lacks (missing, not a regular file, or
/// unreadable), in that order.
pub fn missing_enclave_files(dir: &Path) -> Vec<PathBuf> {
    ENCLAVE_FILES
        .iter()
        .map(|name| dir.join(name))
        .filter(|path| !(path.is_file() && std::fs::File::open(path).is_ok()))
        .collect()
}

/// Decides the security of the participant from the variables, `--enclave` and whether this
/// binary has DDS Security (`built_with_security`). Reads only the enclave directory.
pub fn plan_security(
    env: &SecurityEnv,
    enclave_arg: Option<&str>,
    built_with_security: bool,
) -> Result<SecurityPlan, SecurityError> {
    let mut warnings = Vec::new();
    match env.enable.as_deref() {
        Some("true") => {}
        other => {
            // rcl compares with "true" exactly: `True` or `1` leave security off. Say so.
            if let Some(value) = other.filter(|v| !v.is_empty()) {
                warnings.push(format!(
                    "{ENV_ENABLE}=`{value}` is not `true`: DDS security is off (rcl accepts \
                     exactly `true`)"
                ));
            }
            return Ok(SecurityPlan {
                mode: SecurityMode::Off,
                warnings,
            });
        }
    }
    let strategy = match non_empty(&env.strategy) {
        Some("Enforce") => SecurityStrategy::Enforce,
        Some("Permissive") | None => SecurityStrategy::Permissive,
        Some(other) => {
            warnings.push(format!(
                "{ENV_STRATEGY}=`{other}` is neither `Enforce` nor `Permissive`: Permissive, as \
                 in rcl"
            ));
            SecurityStrategy::Permissive
        }
    };
    let enclave = match non_empty(&env.enclave_override) {
        Some(name) => {
            validate_enclave_name(name).map_err(|e| SecurityError::BadEnclaveOverride {
                name: name.to_string(),
                reason: match e {
                    super::args::RosArgsError::BadEnclave { reason, .. } => reason,
                    other => other.to_string(),
                },
            })?;
            name.to_string()
        }
        None => enclave_arg.unwrap_or("/").to_string(),
    };

    let enforce = strategy == SecurityStrategy::Enforce;
    let unsecured = |enclave: String, reason: String, mut warnings: Vec<String>| {
        let mode = SecurityMode::Unsecured { enclave, reason };
        let summary = SecurityPlan {
            mode: mode.clone(),
            warnings: Vec::new(),
        }
        .summary();
        warnings.push(summary);
        Ok(SecurityPlan { mode, warnings })
    };

    if !built_with_security {
        if enforce {
            return Err(SecurityError::NotBuilt);
        }
        return unsecured(
            enclave,
            "this gearbox_sim was built without the `security` cargo feature".to_string(),
            warnings,
        );
    }
    let Some(keystore) = non_empty(&env.keystore).map(PathBuf::from) else {
        if enforce {
            return Err(SecurityError::NoKeystore);
        }
        return unsecured(enclave, format!("{ENV_KEYSTORE} is not set"), warnings);
    };
    let dir = enclave_dir(&keystore, &enclave);
    if !dir.is_dir() {
        if enforce {
            return Err(SecurityError::MissingEnclave {
                enclave,
                keystore,
                dir,
            });
        }
        return unsecured(
            enclave,
            format!("directory '{}' does not exist", dir.display()),
            warnings,
        );
    }
    let missing = missing_enclave_files(&dir);
    if !missing.is_empty() {
        if enforce {
            return Err(SecurityError::MissingFiles {
                enclave,
                dir,
                missing,
            });
        }
        let names: Vec<String> = missing.iter().map(|p| p.display().to_string()).collect();
        return unsecured(enclave, format!("missing {}", names.join(", ")), warnings);
    }
    Ok(SecurityPlan {
        mode: SecurityMode::Secured {
            enclave,
            dir,
            strategy,
        },
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(enable: &str, strategy: &str, keystore: Option<&Path>) -> SecurityEnv {
        SecurityEnv {
            enable: Some(enable.to_string()),
            strategy: Some(strategy.to_string()),
            keystore: keystore.map(|k| k.display().to_string()),
            enclave_override: None,
        }
    }

    fn enclave_with(files: &[&str]) -> tempfile::TempDir {
        let keystore = tempfile::tempdir().unwrap();
        let dir = keystore.path().join("enclaves/gearbox/sim");
        std::fs::create_dir_all(&dir).unwrap();
        for f in files {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        keystore
    }

    #[test]
    fn security_is_on_only_for_exactly_true() {
        // rcl_security_enabled: strcmp(value, "true") == 0.
        let unset = plan_security(&SecurityEnv::default(), None, true).unwrap();
        assert_eq!(unset.mode, SecurityMode::Off);
        assert!(unset.warnings.is_empty());
        for value in ["True", "1", "yes"] {
            let plan = plan_security(&env(value, "Enforce", None), None, true).unwrap();
            assert_eq!(plan.mode, SecurityMode::Off, "{value}");
            assert!(plan.warnings[0].contains(value), "{:?}", plan.warnings);
        }
    }

    #[test]
    fn enclave_directory_follows_rcl_exact_match_lookup() {
        let k = Path::new("/ks");
        assert_eq!(enclave_dir(k, "/"), PathBuf::from("/ks/enclaves"));
        assert_eq!(
            enclave_dir(k, "/gearbox/sim"),
            PathBuf::from("/ks/enclaves/gearbox/sim")
        );
    }

    #[test]
    fn a_complete_enclave_is_secured_and_the_override_wins_over_the_argument() {
        let keystore = enclave_with(&ENCLAVE_FILES);
        let plan = plan_security(
            &env("true", "Enforce", Some(keystore.path())),
            Some("/gearbox/sim"),
            true,
        )
        .unwrap();
        let SecurityMode::Secured {
            enclave,
            dir,
            strategy,
        } = &plan.mode
        else {
            panic!("{plan:?}");
        };
        assert_eq!(enclave, "/gearbox/sim");
        assert_eq!(dir, &keystore.path().join("enclaves/gearbox/sim"));
        assert_eq!(*strategy, SecurityStrategy::Enforce);
        assert!(
            plan.summary().contains("/gearbox/sim"),
            "{}",
            plan.summary()
        );

        // The override names a directory that does not exist: Enforce names it.
        let mut overridden = env("true", "Enforce", Some(keystore.path()));
        overridden.enclave_override = Some("/other".to_string());
        let err = plan_security(&overridden, Some("/gearbox/sim"), true).unwrap_err();
        assert!(
            matches!(err, SecurityError::MissingEnclave { ref enclave, .. } if enclave == "/other"),
            "{err:?}"
        );
        assert!(err.to_string().contains("enclaves/other"), "{err}");
        overridden.enclave_override = Some("not/absolute".to_string());
        let err = plan_security(&overridden, None, true).unwrap_err();
        assert!(err.to_string().contains(ENV_ENCLAVE_OVERRIDE), "{err}");
    }

    #[test]
    fn enforce_refuses_and_names_what_is_missing() {
        let err = plan_security(&env("true", "Enforce", None), None, true).unwrap_err();
        assert_eq!(err, SecurityError::NoKeystore);
        assert!(err.to_string().contains(ENV_KEYSTORE), "{err}");

        let empty = tempfile::tempdir().unwrap();
        let err = plan_security(
            &env("true", "Enforce", Some(empty.path())),
            Some("/gb"),
            true,
        )
        .unwrap_err();
        assert!(err.to_string().contains("does not exist"), "{err}");
        assert!(err.to_string().contains("enclaves/gb"), "{err}");

        let partial = enclave_with(&["cert.pem", "key.pem", "identity_ca.cert.pem"]);
        let err = plan_security(
            &env("true", "Enforce", Some(partial.path())),
            Some("/gearbox/sim"),
            true,
        )
        .unwrap_err();
        let SecurityError::MissingFiles { ref missing, .. } = err else {
            panic!("{err:?}");
        };
        let names: Vec<_> = missing
            .iter()
            .map(|p| p.file_name().unwrap().to_str().unwrap())
            .collect();
        assert_eq!(
            names,
            [
                "permissions_ca.cert.pem",
                "governance.p7s",
                "permissions.p7s"
            ]
        );
        assert!(err.to_string().contains("governance.p7s"), "{err}");

        let complete = enclave_with(&ENCLAVE_FILES);
        assert_eq!(
            plan_security(
                &env("true", "Enforce", Some(complete.path())),
                Some("/gearbox/sim"),
                false
            )
            .unwrap_err(),
            SecurityError::NotBuilt
        );
    }

    #[test]
    fn permissive_runs_unsecured_and_says_so() {
        // rcl: any strategy other than "Enforce" is permissive; missing files mean no security.
        for strategy in ["Permissive", "", "enforce"] {
            let plan = plan_security(&env("true", strategy, None), None, true).unwrap();
            assert!(
                matches!(plan.mode, SecurityMode::Unsecured { .. }),
                "{strategy}: {plan:?}"
            );
            let last = plan.warnings.last().unwrap();
            assert!(last.contains("WITHOUT DDS security"), "{last}");
            assert!(last.contains(ENV_KEYSTORE), "{last}");
        }
        let lower = plan_security(&env("true", "enforce", None), None, true).unwrap();
        assert!(
            lower.warnings[0].contains("`enforce`"),
            "{:?}",
            lower.warnings
        );

        let partial = enclave_with(&["cert.pem"]);
        let plan = plan_security(
            &env("true", "Permissive", Some(partial.path())),
            Some("/gearbox/sim"),
            true,
        )
        .unwrap();
        assert!(plan.warnings[0].contains("key.pem"), "{:?}", plan.warnings);
        let unbuilt = enclave_with(&ENCLAVE_FILES);
        let plan = plan_security(
            &env("true", "Permissive", Some(unbuilt.path())),
            Some("/gearbox/sim"),
            false,
        )
        .unwrap();
        assert!(plan.warnings[0].contains("feature"), "{:?}", plan.warnings);
    }
}
