"""The benchmark's sections, a module each, run in the order of ``bench/run.py``'s SECTIONS.

Each module has ``run(cfg, shared) -> dict`` (the section's results, with "title", "status" and "target";
``cfg`` the setting of bench/settings.py, ``shared`` what an earlier section leaves a later one, the
alphabet's records for the quality) and ``markdown(result) -> list`` (its part of results.md, from its
"## N." heading); a module with a row in the summary table has ``summary(result) -> list``, and one with
cases run cold in a child process (``run.py --child``) has ``CHILDREN``, case name -> function of the spec.
They import bench/harness.py and bench/settings.py by name: ``run.py`` puts bench/ on sys.path."""
