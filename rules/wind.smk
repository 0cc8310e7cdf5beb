# ---- wind: fluidsim runs -> CF netCDF files, index, checksums, figures
import os


rule generate_wind:
    output:
        nc=f"{WIND_DIR}/wind_{{id}}.nc",
    log:
        f"{RESULTS}/logs/generate_wind/{{id}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/generate_wind/{{id}}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    params:
        config=PROFILE,
    shell:
        "OMP_NUM_THREADS=1 windswarm generate-wind --config {params.config:q} --id {wildcards.id}"
        " --out {output.nc:q} > {log:q} 2>&1"


if WIND.source == "fetch":
    if not RECORDED_INDEX:
        raise ConfigError(
            f"wind.source: fetch needs the committed {WIND_DIR}/index.csv and SHA256SUMS"
        )

    # wind.source: fetch downloads the canonical files (checked against the committed
    # SHA256SUMS, resumed when interrupted) instead of simulating them
    rule fetch_wind:
        output:
            nc=f"{WIND_DIR}/wind_{{id}}.nc",
        log:
            f"{RESULTS}/logs/fetch_wind/{{id}}.log",
        resources:
            runtime=30,
        params:
            url=WIND.url,
            data_dir=lambda w, output: os.path.dirname(output.nc),
        shell:
            "windswarm fetch --ids {wildcards.id} --url {params.url:q}"
            " --dest {params.data_dir:q} > {log:q} 2>&1"

    ruleorder: fetch_wind > generate_wind


if RECORDED_INDEX:

    # a recorded (committed) index is the reference: regenerated files are checked
    # against it, and single targets need only the fields they use, not the index rule
    rule check_wind_index:
        input:
            nc=wind_files(),
            index=f"{WIND_DIR}/index.csv",
            sums=f"{WIND_DIR}/SHA256SUMS",
        output:
            f"{RESULTS}/wind_index_checked.txt",
        log:
            f"{RESULTS}/logs/check_wind_index.log",
        params:
            data_dir=lambda w, input: os.path.dirname(input.index),
        shell:
            "windswarm index-wind {input.nc:q} --data-dir {params.data_dir:q} > {output:q} 2> {log:q}"

else:

    rule index_wind:
        # no recorded index (smoke, a new profile): these files become the reference
        input:
            wind_files(),
        output:
            index=f"{WIND_DIR}/index.csv",
            sums=f"{WIND_DIR}/SHA256SUMS",
            fingerprints=f"{WIND_DIR}/fingerprints.nc4",
        log:
            f"{RESULTS}/logs/index_wind.log",
        params:
            data_dir=lambda w, output: os.path.dirname(output.index),
        shell:
            "windswarm index-wind {input:q} --data-dir {params.data_dir:q} > {log:q} 2>&1"


rule verify_wind:
    # the whole folder: every field's level, plus extra files and an edited index.
    # fingerprints.nc4 (committed, or written by index_wind) is read by verify and pinned by
    # SHA256SUMS; it is no declared input, so planning needs only the two manifests.
    input:
        wind_files(),
        index=f"{WIND_DIR}/index.csv",
    output:
        f"{RESULTS}/wind_verified.txt",
    log:
        f"{RESULTS}/logs/verify_wind.log",
    params:
        data_dir=lambda w, input: os.path.dirname(input.index),
    shell:
        "windswarm verify {params.data_dir:q} > {output:q} 2> {log:q}"


rule verify_wind_field:
    # what later stages depend on: one field checked against the recorded manifests
    # (ancient: a committed index is the reference, never rebuilt for a single target).
    # Bit-identical or equivalent (regenerated on other hardware, within the measured
    # tolerance of docs/wind_verification.md, said once in the log) goes on; a fault or a
    # different flow stops the pipeline here.
    input:
        nc=f"{WIND_DIR}/wind_{{id}}.nc",
        index=ancient(f"{WIND_DIR}/index.csv"),
        sums=ancient(f"{WIND_DIR}/SHA256SUMS"),
    output:
        f"{RESULTS}/verified/wind_{{id}}.ok",
    log:
        f"{RESULTS}/logs/verify_wind/{{id}}.log",
    params:
        data_dir=lambda w, input: os.path.dirname(input.index),
    shell:
        "windswarm verify {params.data_dir:q} --ids {wildcards.id} > {output:q} 2> {log:q}"


rule plot_re_evolution:
    input:
        wind_files(),
        index=f"{WIND_DIR}/index.csv",
    output:
        report(
            "figures/re_evolution.pdf",
            caption="../report/re_evolution.rst",
            category="1 Winds",
            subcategory="dataset",
            labels={"result": "Reynolds number over time", "paper": "Fig. 3"},
        ),
    log:
        f"{RESULTS}/logs/plot_re_evolution.log",
    params:
        data_dir=lambda w, input: os.path.dirname(input.index),
    shell:
        "windswarm plot-re-evolution --data-dir {params.data_dir:q} --out {output:q} > {log:q} 2>&1"


rule plot_wind_snapshots:
    input:
        nc=f"{WIND_DIR}/wind_{TEST_IDS[0]}.nc",
    output:
        report(
            "figures/wind_snapshots.pdf",
            caption="../report/wind_snapshots.rst",
            category="1 Winds",
            subcategory="dataset",
            labels={"result": "vorticity snapshots", "paper": "-"},
        ),
    log:
        f"{RESULTS}/logs/plot_wind_snapshots.log",
    shell:
        "windswarm plot-wind-snapshots --wind {input.nc:q} --out {output:q} > {log:q} 2>&1"


rule wind_stage:
    input:
        f"{WIND_DIR}/index.csv",
        f"{RESULTS}/wind_verified.txt",
        "figures/re_evolution.pdf",
        "figures/wind_snapshots.pdf",


rule winds:
    # the winds-only route (wind_data/README.md): the fields built (or fetched), checked
    # against the recorded index (or indexed, for a new profile) and verified; no figure,
    # no training
    input:
        f"{WIND_DIR}/index.csv",
        f"{RESULTS}/wind_verified.txt",
        *([f"{RESULTS}/wind_index_checked.txt"] if RECORDED_INDEX else []),
