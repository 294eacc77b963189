"""ProcHouse, the embedded procedural world: generator, renderer, simulator, ground truth, episodes.

Entry points: ``generator.generate_house``, ``simulator.ProcHouseSimulator``,
``scene_io.save_scene``/``load_scene``, ``episodes.generate_episodes``, ``viz.render_frame_png``,
``viz.render_topdown_png``; datasets by name through :mod:`procompnav.sim.datasets`. Submodules
are imported on use so that ``import procompnav.sim`` stays light.
"""
