//! One module per subcommand.

pub(crate) mod ablation;
pub(crate) mod check_config;
pub(crate) mod detect;
pub(crate) mod engage;
pub(crate) mod figures;
pub(crate) mod fleet;
pub(crate) mod hold;
pub(crate) mod isolated_child;
pub(crate) mod keygen;
pub(crate) mod kill;
pub(crate) mod replay;
pub(crate) mod reset;
pub(crate) mod run;
pub(crate) mod sim;
pub(crate) mod status;
