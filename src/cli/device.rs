//! The renderer's settings from the environment, shared by the viewer and `render`:
//! `BVH_STUDIO_VALIDATION` (`1` requires the validation layer, `0` turns it off; unset, debug
//! builds use it when it is installed and say so on stderr when it is not), `BVH_STUDIO_GPU`
//! (a device by name) and the test hook `BVH_STUDIO_FAIL_AT_STEP` (construction step N fails).

use crate::render::ContextOptions;

/// What `BVH_STUDIO_VALIDATION` and the build ask of the validation layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValidationChoice {
    /// Off.
    Off,
    /// On when the layer is installed, otherwise off with a warning.
    IfInstalled,
    /// On; starting the renderer fails when the layer is missing.
    Required,
}

/// The choice for the variable's value `setting` in a debug or release build.
pub fn choose_validation(
    setting: Option<&str>,
    debug_build: bool,
) -> Result<ValidationChoice, String> {
    match setting.map(str::trim) {
        Some("1") => Ok(ValidationChoice::Required),
        Some("0") => Ok(ValidationChoice::Off),
        None | Some("") if debug_build => Ok(ValidationChoice::IfInstalled),
        None | Some("") => Ok(ValidationChoice::Off),
        Some(other) => Err(format!(
            "error: BVH_STUDIO_VALIDATION must be 1 (required) or 0 (off), not `{other}`"
        )),
    }
}

/// The one-line warning of a debug build that runs without the layer.
pub const NO_VALIDATION_WARNING: &str = "warning: the Vulkan validation layer is not installed \
    (package vulkan-validationlayers); running without it";

/// Whether to turn validation on, from the environment and the build; prints
/// [`NO_VALIDATION_WARNING`] when a debug build goes on without the layer.
pub fn validation_from_environment() -> anyhow::Result<bool> {
    let setting = std::env::var("BVH_STUDIO_VALIDATION").ok();
    let choice = choose_validation(setting.as_deref(), cfg!(debug_assertions))
        .map_err(crate::cli::InputError)?;
    Ok(match choice {
        ValidationChoice::Off => false,
        ValidationChoice::Required => true,
        ValidationChoice::IfInstalled => {
            let installed = crate::render::validation_layer_installed();
            if !installed {
                eprintln!("{NO_VALIDATION_WARNING}");
            }
            installed
        }
    })
}

/// A number from the environment variable `name`, if it holds one.
pub fn number_from_environment(name: &str) -> Option<u64> {
    std::env::var(name).ok()?.trim().parse().ok()
}

/// The renderer's options from the environment.
pub fn context_options() -> anyhow::Result<ContextOptions> {
    Ok(ContextOptions {
        validation: validation_from_environment()?,
        preferred_device: std::env::var("BVH_STUDIO_GPU").ok(),
        validation_log: None,
        fail_at_step: number_from_environment("BVH_STUDIO_FAIL_AT_STEP"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_requires_validation_and_zero_turns_it_off_in_any_build() {
        for debug_build in [false, true] {
            assert_eq!(
                choose_validation(Some("1"), debug_build),
                Ok(ValidationChoice::Required)
            );
            assert_eq!(
                choose_validation(Some("0"), debug_build),
                Ok(ValidationChoice::Off)
            );
        }
    }

    #[test]
    fn unset_debug_builds_use_the_layer_if_installed_and_release_builds_do_not() {
        assert_eq!(
            choose_validation(None, true),
            Ok(ValidationChoice::IfInstalled)
        );
        assert_eq!(
            choose_validation(Some(""), true),
            Ok(ValidationChoice::IfInstalled)
        );
        assert_eq!(choose_validation(None, false), Ok(ValidationChoice::Off));
    }

    #[test]
    fn another_value_is_an_error_that_names_it() {
        let error = choose_validation(Some("yes"), true).expect_err("not 0 or 1");
        assert!(error.contains("`yes`"), "{error}");
        assert!(NO_VALIDATION_WARNING.lines().count() == 1);
    }
}
