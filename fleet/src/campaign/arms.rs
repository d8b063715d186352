//! The campaign file's deployer arms (`[robots.arms.ID]`): each names a deployer of the
//! campaign and is checked as the planner checks an arm, the error naming the field.

use std::collections::BTreeMap;

use stinger_plan::{DeployerArm, PlanError};

use super::error::{invalid, CampaignError};

/// Checks every arm of `arms` against the campaign's `deployers`.
pub(super) fn check(
    arms: &BTreeMap<String, DeployerArm>,
    deployers: &[String],
) -> Result<(), CampaignError> {
    for (id, arm) in arms {
        if !deployers.contains(id) {
            return Err(invalid(
                format!("robots.arms.{id}"),
                id,
                format!("a deployer of robots.deployers: {}", deployers.join(", ")),
            ));
        }
        arm.validate().map_err(|e| match e {
            PlanError::OutOfRange {
                field,
                value,
                allowed,
            } => invalid(
                format!("robots.arms.{id}.{}", field.trim_start_matches("arm.")),
                value.to_string(),
                format!("allowed {allowed}"),
            ),
            other => invalid(format!("robots.arms.{id}"), "", other.to_string()),
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use stinger_plan::DeployerArm;

    use crate::campaign::file::tests::resolve;

    #[test]
    fn each_deployer_has_its_arm_and_a_bad_one_is_named() {
        let c = resolve("[robots.arms.d1]\nreach_m = 1.6\nbase_x_m = [-0.3, 0.3]").unwrap();
        let arm = c.robots.arm_of("d1");
        assert_eq!((arm.reach_m, arm.base_x_m), (1.6, [-0.3, 0.3]));
        assert_eq!(arm.base_height_m, DeployerArm::default().base_height_m);
        assert_eq!(c.robots.arm_of("d9"), DeployerArm::default());
        for (table, words) in [
            (
                "[robots.arms.d1]\nreach_m = 0.5",
                "robots.arms.d1.reach_m = 0.5",
            ),
            (
                "[robots.arms.d1]\nwrist_yaw_rad = [0.3, -0.3]",
                "robots.arms.d1.wrist_yaw_rad[1]",
            ),
            (
                "[robots.arms.d1]\npayload_kg = -1",
                "robots.arms.d1.payload_kg",
            ),
            (
                "[robots.arms.d2]\nreach_m = 1.6",
                "a deployer of robots.deployers: d1",
            ),
        ] {
            let e = resolve(table).unwrap_err().to_string();
            assert!(e.contains(words) && e.contains("allowed"), "{table}: {e}");
        }
        let e = resolve("[robots.arms.d1]\nreach = 1.6")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown field `reach`"),
            "an unknown arm field is refused: {e}"
        );
    }

    #[test]
    fn the_two_arms_sample_gives_each_deployer_its_arm() {
        let text = include_str!("../../campaigns/koutzi-two-arms.toml");
        let mine = crate::mine::koutzi_sample().unwrap();
        let c = crate::campaign::CampaignFile::from_toml_str(text, "koutzi-two-arms.toml")
            .unwrap()
            .resolve(
                std::path::Path::new("fleet/campaigns/koutzi-two-arms.toml"),
                &crate::campaign::of_mine::sites_of(&mine),
            )
            .unwrap();
        assert_eq!(c.robots.arm_of("d1"), DeployerArm::default());
        let d2 = c.robots.arm_of("d2");
        assert!(d2.reach_m > DeployerArm::default().reach_m, "{d2:?}");
        assert_eq!((c.robots.stingers.len(), c.robots.deployers.len()), (3, 2));
    }
}
