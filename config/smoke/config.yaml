# Snakemake profile: `snakemake --profile config/smoke [targets]` runs the smoke profile
# (config/smoke.yaml) without the --configfile/targets parsing trap of Snakemake 9.
configfile: config/smoke.yaml
cores: 2
printshellcmds: true
rerun-incomplete: true
