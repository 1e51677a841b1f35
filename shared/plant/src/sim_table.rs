//! [`PlantParams`] from a cell configuration's `[sim]` table: the one place it is parsed, for
//! the simulator and for the tools that draw the simulated cell.

use crate::error::PlantError;
use crate::params::PlantParams;

impl PlantParams {
    /// The plant of the `[sim]` table `sim` (missing fields take their defaults, unknown ones
    /// are errors), with the camera's markers from the part's `markers` (`[part] markers`) and,
    /// when given, `seed` in place of `sim.seed`; checked by [`PlantParams::validate`].
    pub fn from_sim_table(
        sim: &toml::Table,
        markers: &[[f64; 2]],
        seed: Option<u64>,
    ) -> Result<PlantParams, PlantError> {
        let mut params: PlantParams = toml::Value::Table(sim.clone())
            .try_into()
            .map_err(|e: toml::de::Error| PlantError::Unreadable { why: e.to_string() })?;
        params.camera.markers = markers.to_vec();
        if let Some(s) = seed {
            params.seed = s;
        }
        params.validate()?;
        Ok(params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    #[test]
    fn an_empty_table_is_the_default_plant_with_the_parts_markers() {
        let markers = [[-0.01, 0.0], [0.01, 0.0]];
        let p = PlantParams::from_sim_table(&toml::Table::new(), &markers, None).unwrap();
        assert_eq!(p.camera.markers, markers.to_vec());
        assert_eq!(p.arm, PlantParams::default().arm);
        assert_eq!(p.seed, PlantParams::default().seed);
        let p = PlantParams::from_sim_table(&table("seed = 4\n[arm]\ntau_max = 2.5"), &markers, Some(9)).unwrap();
        assert_eq!((p.seed, p.arm.tau_max), (9, 2.5));
    }

    #[test]
    fn pallets_with_pockets_round_trip_through_a_table() {
        let part = PlantParams::default().part;
        let nest = crate::NestParams::seated([-0.1, 0.4, 0.3], &part, crate::Presentation::Upright).unwrap();
        let params = PlantParams {
            pallets: vec![crate::PalletParams {
                outline: vec![[-0.3, 0.2], [0.0, 0.2], [0.0, 0.25], [-0.3, 0.25]],
                nests: vec![nest],
            }],
            ..PlantParams::default()
        };
        let text = toml::to_string(&params).unwrap();
        let back = PlantParams::from_sim_table(&table(&text), &params.camera.markers, None).unwrap();
        assert_eq!(back.pallets, params.pallets);
        assert!(text.contains("style = \"pocket\""), "{text}");
    }

    #[test]
    fn unknown_and_bad_fields_are_named() {
        let markers = [[-0.01, 0.0], [0.01, 0.0]];
        let e = PlantParams::from_sim_table(&table("[arm]\ntau_mx = 2.5"), &markers, None).unwrap_err();
        assert!(
            matches!(&e, PlantError::Unreadable { why } if why.contains("tau_mx")),
            "{e}"
        );
        let e = PlantParams::from_sim_table(&table("[arm]\ntau_max = -1.0"), &markers, None).unwrap_err();
        assert!(
            matches!(&e, PlantError::InvalidParam { field, .. } if field == "arm.tau_max"),
            "{e}"
        );
    }
}
