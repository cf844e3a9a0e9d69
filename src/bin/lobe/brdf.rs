//! `lobe brdf`: the directional albedo of an Ashikhmin–Shirley material, and a picture of its lobe.

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use glam::Vec3;
use lobe::albedo::{direction_from_degrees, directional_albedo};
use lobe::brdf::{AshikhminShirley, Material};
use lobe::output;
use lobe::plot::{LobePlot, plot_lobe};
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum BrdfCommand {
    /// Print the directional albedo ∫ f cos θi dωi as CSV (theta_deg,phi_deg,r,g,b), by
    /// deterministic quadrature (see `lobe::albedo`), for each view direction (θ, φ).
    Albedo {
        #[command(flatten)]
        material: MaterialArgs,
        /// Polar angles of the view direction from the normal, degrees in [0, 90).
        #[arg(long, value_delimiter = ',', default_values_t = [0.0, 30.0, 60.0, 80.0, 89.0], allow_negative_numbers = true)]
        theta: Vec<f64>,
        /// Azimuths of the view direction measured from the tangent u, degrees.
        #[arg(long, value_delimiter = ',', default_values_t = [0.0, 90.0], allow_negative_numbers = true)]
        phi: Vec<f64>,
    },
    /// Draw the lobe (f·cos θi in and across the plane of incidence) into a PNG.
    Plot {
        #[command(flatten)]
        material: MaterialArgs,
        /// Polar angle of the view direction, degrees in [0, 90).
        #[arg(long, default_value_t = 45.0, allow_negative_numbers = true)]
        theta: f64,
        /// Azimuth of the view direction from u, degrees.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        phi: f64,
        /// The PNG to write.
        #[arg(short, long)]
        output: PathBuf,
    },
}

/// The four parameters of the paper. Reflectances take one number or `r,g,b`.
#[derive(Args)]
pub struct MaterialArgs {
    /// Specular reflectance at normal incidence, in [0, 1].
    #[arg(long, value_parser = parse_rgb, allow_negative_numbers = true)]
    rs: Vec3,
    /// Diffuse reflectance of the substrate, in [0, 1]; 0 for a metal.
    #[arg(long, value_parser = parse_rgb, default_value = "0", allow_negative_numbers = true)]
    rd: Vec3,
    /// Exponent along the tangent u, >= 0.
    #[arg(long, allow_negative_numbers = true)]
    nu: f32,
    /// Exponent along v, >= 0.
    #[arg(long, allow_negative_numbers = true)]
    nv: f32,
}

impl MaterialArgs {
    fn material(&self) -> Result<Material> {
        let m = AshikhminShirley::new(self.rs, self.rd, self.nu, self.nv).context("invalid material")?;
        Ok(Material::AshikhminShirley(m))
    }

    fn describe(&self) -> String {
        let rgb =
            |v: Vec3| if v.x == v.y && v.y == v.z { format!("{}", v.x) } else { format!("{},{},{}", v.x, v.y, v.z) };
        format!("rs={} rd={} nu={} nv={}", rgb(self.rs), rgb(self.rd), self.nu, self.nv)
    }
}

fn parse_rgb(s: &str) -> Result<Vec3, String> {
    let parts: Result<Vec<f32>, _> = s.split(',').map(|p| p.trim().parse::<f32>()).collect();
    match parts.as_deref() {
        Ok([v]) => Ok(Vec3::splat(*v)),
        Ok([r, g, b]) => Ok(Vec3::new(*r, *g, *b)),
        _ => Err(format!("'{s}': expected one number or three separated by commas (r,g,b)")),
    }
}

fn view_direction(theta: f64, phi: f64) -> Result<Vec3> {
    if !(0.0..90.0).contains(&theta) {
        bail!("--theta {theta}: expected an angle in [0, 90) degrees");
    }
    if !phi.is_finite() {
        bail!("--phi {phi}: expected a finite angle in degrees");
    }
    Ok(direction_from_degrees(theta, phi))
}

pub fn run(command: BrdfCommand) -> Result<()> {
    match command {
        BrdfCommand::Albedo { material, theta, phi } => {
            let m = material.material()?;
            let views: Vec<(f64, f64, Vec3)> = theta
                .iter()
                .flat_map(|&t| phi.iter().map(move |&p| (t, p)))
                .map(|(t, p)| Ok((t, p, view_direction(t, p)?)))
                .collect::<Result<_>>()?;
            out!("theta_deg,phi_deg,r,g,b");
            for (t, p, wo) in views {
                let a = directional_albedo(&m, wo).value;
                out!("{t},{p},{:.6},{:.6},{:.6}", a.x, a.y, a.z);
            }
            Ok(())
        }
        BrdfCommand::Plot { material, theta, phi, output } => {
            output::check_extension("-o", &output, "png")?;
            let m = material.material()?;
            let wo = view_direction(theta, phi)?;
            let caption = format!("Ashikhmin–Shirley {}, view θ={theta}° φ={phi}°", material.describe());
            plot_lobe(&LobePlot { material: &m, wo, caption }, &output)?;
            eprintln!("wrote {}", output.display());
            Ok(())
        }
    }
}
