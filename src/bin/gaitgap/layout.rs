//! `gaitgap layout`: the shared-memory layout of this build (compared with the Python side by the tests).

use gaitgap::bridge::layout::{
    Capacity, CommandHeader, Control, Header, StateHeader, PROTOCOL_VERSION,
};
use serde_json::json;

/// Options of `gaitgap layout`.
#[derive(clap::Args)]
pub struct LayoutArgs {
    /// Camera width [px] to size the image regions for.
    #[arg(long, default_value_t = 0)]
    image_width: u32,
    /// Camera height [px].
    #[arg(long, default_value_t = 0)]
    image_height: u32,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &LayoutArgs) -> anyhow::Result<()> {
    let header = Header::new(Capacity {
        image_width: args.image_width,
        image_height: args.image_height,
        ..Capacity::default()
    });
    let regions: serde_json::Map<String, serde_json::Value> = header
        .layout
        .fields()
        .iter()
        .map(|(name, r)| (name.to_string(), json!([r.offset, r.size])))
        .collect();
    let report = json!({
        "protocol_version": PROTOCOL_VERSION,
        "header_size": header.header_size,
        "total_size": header.total_size,
        "state_header_size": std::mem::size_of::<StateHeader>(),
        "command_header_size": std::mem::size_of::<CommandHeader>(),
        "control_size": std::mem::size_of::<Control>(),
        "regions": regions,
    });
    if args.json {
        println!("{report}");
    } else {
        println!(
            "protocol version {PROTOCOL_VERSION}, segment {} bytes",
            header.total_size
        );
        for (name, r) in header.layout.fields() {
            println!("  {name:<16} offset {:>9}  size {:>9}", r.offset, r.size);
        }
    }
    Ok(())
}
