# Snakemake profile: `snakemake --profile config/default [targets]` runs the default profile
# (config/default.yaml) without the --configfile/targets parsing trap of Snakemake 9.
configfile: config/default.yaml
cores: 2
printshellcmds: true
rerun-incomplete: true
