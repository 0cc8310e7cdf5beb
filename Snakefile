# windswarm: reproduction of Patino et al., RA-L 2023 (aerial robot swarms in turbulent winds).
#
#   snakemake --cores 2 all                                   # the paper, default profile
#   snakemake --cores 2 winds                                 # the wind fields only
#   snakemake --cores 2 studies                               # the studies of docs/studies.md
#   snakemake --cores 2 --configfile config/smoke.yaml all    # CI-sized run
#   snakemake --cores 2 figures/re_evolution.pdf              # one figure and what it needs

from snakemake.utils import min_version

min_version("9.0")


report: "report/workflow.rst"


include: "rules/common.smk"
# ---- stages: wind -> swarm -> training -> evaluation -> figures
include: "rules/wind.smk"
include: "rules/swarm.smk"
include: "rules/train.smk"
include: "rules/evaluate.smk"
include: "rules/figures.smk"
include: "rules/anticipation.smk"
include: "rules/studies.smk"


rule all:
    default_target: True
    input:
        get_final_output(),


rule studies:
    # the conditions and budget studies (workflow.studies): about 2.5 h more on 2 cores
    # when trained from scratch, so they are not part of `all`
    input:
        studies_output(),
