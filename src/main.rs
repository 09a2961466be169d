//! `microrobot`: builds the FMUs and runs the paper's scenarios.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(version, about = "Vibration-driven micro-robot as FMI 2.0 co-simulation FMUs")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Build every FMU (release) and package it as <ModelIdentifier>.fmu.
    Fmus {
        /// Folder for the .fmu files.
        #[arg(long, default_value = "out/fmus")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Cmd::Fmus { out } => microrobot::package::build_all(&out).map(|paths| {
            for p in paths {
                println!("{}", p.display());
            }
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
