# Snakemake profile: `snakemake --profile config/paper [targets]` runs the paper profile
# (config/paper.yaml) without the --configfile/targets parsing trap of Snakemake 9.
configfile: config/paper.yaml
cores: 2
printshellcmds: true
rerun-incomplete: true
