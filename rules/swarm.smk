# ---- swarm: the simulator's own figure (paper Fig. 1)


rule plot_scenario:
    input:
        nc=f"{WIND_DIR}/wind_{TEST_IDS[0]}.nc",
        ok=verified_winds(TEST_IDS[:1]),
    output:
        report(
            "figures/scenario.pdf",
            caption="../report/scenario.rst",
            category="1 Winds",
            subcategory="scenario",
            labels={"result": "robots in the wind", "paper": "Fig. 1"},
        ),
    log:
        f"{RESULTS}/logs/plot_scenario.log",
    params:
        config=PROFILE,
    shell:
        "windswarm plot-scenario --config {params.config:q} --wind {input.nc:q} --out {output:q}"
        " > {log:q} 2>&1"
