"""The ecs-loco demo game: a pyglet 3D level with procedural and keyframe-animated creatures.

Run it with ``python -m demo_game`` (``--help`` lists the flags). Layout:

==============  ==============================================================
``__main__``    command line, the no-display check, dispatch to the modes
``app``         the window, the fixed-tick loop (accumulator), input, HUD wiring
``world``       what lives in the level: player, keyframe twins, gallery, crowd
``level``       the level as pure data (terrain + obstacles + decorations)
``meshes``      unit meshes (sphere, tapered cylinder, box, disc, terrain grid)
``instances``   numpy builders of per-instance rows from the packed columns
``render``      shaders, the frame uniforms, instanced drawables, the scene
``camera``      the orbit/follow camera (pure maths)
``transforms``  4x4 matrix helpers (pure maths)
``debug``       debug-view line and sphere builders (numpy)
``hud``         on-screen text: status lines, help (H), feature panel (I)
``features``    the feature switches (F1-F6): keys, HUD labels, explanations
``dust``        footstep dust puffs (a ring of short-lived instances)
``bench``       ``--bench``: the thesis's four-run comparison
==============  ==============================================================

Conventions, once for the whole package: world frame as in :mod:`ecs_loco`
(right-handed, +Y up, metres, seconds). Matrices are numpy ``(4, 4)``
float arrays acting on column vectors (``p' = M @ p``), row-major in numpy;
they are handed to OpenGL column-major, i.e. as ``M.T`` flattened
(:func:`demo_game.transforms.gl_mat`). Per-instance model matrices are
packed the same way into instance rows (see :mod:`demo_game.instances`).
Colours are linear RGBA floats in [0, 1].
"""
