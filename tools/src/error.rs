//! What a command's failure was, and the exit code that says so (in the manner of
//! cargo-nextest's exit codes): a script can tell a missed bar from a bad file or a broken run.

use std::fmt;
use std::process::ExitCode;

use snake_sil::SilError;
use snake_sim::SpecError;

/// The kinds of failure, each with its exit code. Clap's own usage errors exit with 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// A check the command was asked to make did not hold: an evaluation under `--min-success` or
    /// `--min-speed`, a posture that missed its angles.
    CheckFailed,
    /// Input refused: a robot spec, policy blob, posture, log or key that does not parse or
    /// validate, or a flag value the command cannot take.
    BadInput,
    /// A file could not be read or written.
    Io,
    /// The run itself failed: a bus, the simulator, the trainer.
    RunFailed,
}

impl Failure {
    /// Every kind, in exit-code order, with its code and what it means (`snake --help` lists them).
    pub const ALL: [(Failure, u8, &'static str); 4] = [
        (
            Failure::CheckFailed,
            1,
            "a check asked for did not hold (--min-success, --min-speed, a posture missed)",
        ),
        (Failure::BadInput, 3, "input refused: a spec, blob, posture, log, key or flag value"),
        (Failure::Io, 4, "a file could not be read or written"),
        (Failure::RunFailed, 5, "the run failed: a bus, the simulator or the trainer"),
    ];

    /// The process exit code.
    pub fn code(self) -> u8 {
        Self::ALL.iter().find(|(f, ..)| *f == self).map_or(5, |(_, c, _)| *c)
    }
}

/// A command's failure: its kind and the message for the user.
#[derive(Debug)]
pub struct Error {
    /// What kind of failure.
    pub kind: Failure,
    message: String,
}

impl Error {
    /// A failure of `kind`.
    pub fn new(kind: Failure, message: impl Into<String>) -> Self {
        Self { kind, message: message.into() }
    }

    /// A check that did not hold.
    pub fn check(message: impl Into<String>) -> Self {
        Self::new(Failure::CheckFailed, message)
    }

    /// Input refused.
    pub fn input(message: impl Into<String>) -> Self {
        Self::new(Failure::BadInput, message)
    }

    /// The exit code of this failure.
    pub fn exit_code(&self) -> ExitCode {
        ExitCode::from(self.kind.code())
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// A message without a kind: the run failed.
impl From<String> for Error {
    fn from(message: String) -> Self {
        Self::new(Failure::RunFailed, message)
    }
}

impl From<&str> for Error {
    fn from(message: &str) -> Self {
        Self::new(Failure::RunFailed, message)
    }
}

impl From<SpecError> for Error {
    fn from(e: SpecError) -> Self {
        let kind = match &e {
            SpecError::Io(..) => Failure::Io,
            SpecError::File(_, inner) if matches!(**inner, SpecError::Io(..)) => Failure::Io,
            _ => Failure::BadInput,
        };
        Self::new(kind, e.to_string())
    }
}

/// A task the environment refused: the flags that named it were wrong.
impl From<snake_env::EnvError> for Error {
    fn from(e: snake_env::EnvError) -> Self {
        Self::input(e.0)
    }
}

impl From<SilError> for Error {
    fn from(e: SilError) -> Self {
        match e {
            SilError::Spec(e) => e.into(),
            SilError::Policy(_) | SilError::Posture(_) => Self::input(e.to_string()),
            SilError::Bus(_) => Self::new(Failure::RunFailed, e.to_string()),
        }
    }
}

/// A file operation's error, with the path it was about.
pub fn io(path: &std::path::Path, e: std::io::Error) -> Error {
    Error::new(Failure::Io, format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_has_its_own_code_and_none_is_clap_s() {
        let codes: Vec<u8> = Failure::ALL
            .iter()
            .map(|(f, c, _)| {
                assert_eq!(f.code(), *c);
                *c
            })
            .collect();
        assert_eq!(codes, [1, 3, 4, 5]);
        let spec = SpecError::File("x.toml".into(), Box::new(SpecError::Invalid("modules = 2".into())));
        assert_eq!(Error::from(spec).kind, Failure::BadInput);
        assert_eq!(Error::from("bus down".to_string()).kind, Failure::RunFailed);
    }
}
