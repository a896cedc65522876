//! The command line, parsed by hand: the controller depends on `elbow-msgs` alone.

use std::time::Duration;

pub const USAGE: &str = "usage: elbow-controller [SERVICE] [--samples N] [--seconds T]";

/// The service the node publishes on unless its config names another.
const DEFAULT_SERVICE: &str = "elbow/torque";

/// What to subscribe to and when to stop.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    pub service: String,
    /// Stop after this many samples.
    pub samples: Option<u64>,
    /// Stop after this long, counted from the start (waiting for the service included).
    pub seconds: Option<Duration>,
}

impl Options {
    /// Parses the arguments after the program name; `Ok(None)` when help was asked for.
    pub fn parse(args: impl IntoIterator<Item = String>) -> Result<Option<Self>, String> {
        let mut options = Self {
            service: DEFAULT_SERVICE.to_owned(),
            samples: None,
            seconds: None,
        };
        let mut service_given = false;
        let mut args = args.into_iter();
        while let Some(arg) = args.next() {
            let mut value = |flag: &str| args.next().ok_or(format!("{flag}: needs a value"));
            match arg.as_str() {
                "-h" | "--help" => return Ok(None),
                "--samples" => {
                    let text = value("--samples")?;
                    let n: u64 = text
                        .parse()
                        .ok()
                        .filter(|&n| n > 0)
                        .ok_or(format!("--samples {text}: must be a whole number above 0"))?;
                    options.samples = Some(n);
                }
                "--seconds" => {
                    let text = value("--seconds")?;
                    let seconds = text
                        .parse::<f64>()
                        .ok()
                        .and_then(|s| Duration::try_from_secs_f64(s).ok())
                        .filter(|d| !d.is_zero())
                        .ok_or(format!(
                            "--seconds {text}: must be a number of seconds above 0"
                        ))?;
                    options.seconds = Some(seconds);
                }
                flag if flag.starts_with('-') => return Err(format!("{flag}: unknown option")),
                _ if service_given => return Err(format!("{arg}: only one SERVICE is taken")),
                _ => {
                    options.service = arg;
                    service_given = true;
                }
            }
        }
        Ok(Some(options))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Option<Options>, String> {
        Options::parse(args.iter().map(|a| a.to_string()))
    }

    #[test]
    fn defaults_to_the_node_default_service_without_limits() {
        let options = parse(&[]).unwrap().unwrap();
        assert_eq!(options.service, "elbow/torque");
        assert_eq!((options.samples, options.seconds), (None, None));
    }

    #[test]
    fn takes_a_service_and_both_limits_in_any_order() {
        let options = parse(&["--seconds", "1.5", "lab/torque", "--samples", "10"])
            .unwrap()
            .unwrap();
        assert_eq!(options.service, "lab/torque");
        assert_eq!(options.samples, Some(10));
        assert_eq!(options.seconds, Some(Duration::from_millis(1500)));
    }

    #[test]
    fn refuses_what_it_cannot_honour() {
        for args in [
            &["--samples", "0"][..],
            &["--samples", "-3"],
            &["--seconds", "0"],
            &["--seconds", "NaN"],
            &["--seconds"],
            &["--fast"],
            &["a/torque", "b/torque"],
        ] {
            assert!(parse(args).is_err(), "{args:?} was accepted");
        }
        assert_eq!(parse(&["--help"]), Ok(None));
    }
}
