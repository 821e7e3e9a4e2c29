site_name: pydem-edu
site_description: An educational 2-D discrete element method that reproduces Banton et al. (2009)
docs_dir: docs
theme:
  name: material
  features: [navigation.sections, content.code.copy]
markdown_extensions:
  - admonition
  - tables
  - toc: {permalink: true}
  - pymdownx.arithmatex: {generic: true}
  - pymdownx.superfences
extra_javascript:
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - mkdocs-jupyter:
      include: ["tutorials/*.py"]
      execute: true
      allow_errors: false
      include_source: true
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            docstring_options: {warn_unknown_params: false, warn_missing_types: false}
            show_source: false
            show_root_heading: true
            heading_level: 2
not_in_nav: |
  tutorials/README.md
nav:
  - Getting started: index.md
  - Concepts: concepts.md
  - "Reading the paper: gaps and choices": paper-notes.md
  - "Section 3: the 45° avalanche": section3.md
  - "Section 4: repose and chutes": section4.md
  - "Your own slope, your own scenario kind": scenarios.md
  - Parameter sweeps: sweeps.md
  - Performance: performance.md
  - Reliability: reliability.md
  - Results:
      - Table 2: results/table2.md
      - Table 2 as an ensemble (five packings): results/table2_ensemble.md
      - Table 2 (quick version): results/quick/table2.md
      - Section 4: results/section4.md
      - The tutorials' full versions: results/tutorials.md
  - Tutorials:
      - 1 Contact laws: tutorials/01_contact_laws.py
      - 2 Bodies: tutorials/02_bodies.py
      - 3 Mechanics and measurements: tutorials/03_mechanics.py
      - 4 Particle shape: tutorials/04_particle_shape.py
      - 5 Friction: tutorials/05_friction.py
      - 6 Restitution: tutorials/06_restitution.py
      - 7 Damping against restitution: tutorials/07_damping_against_restitution.py
      - 8 Angle of repose: tutorials/08_angle_of_repose.py
      - 9 Chute experiments: tutorials/09_chute_experiments.py
      - 10 Your own contact law: tutorials/10_your_own_contact_law.py
      - "Answers: tutorial 1": tutorials/answers/01_contact_laws.md
      - "Answers: tutorial 2": tutorials/answers/02_bodies.md
      - "Answers: tutorial 3": tutorials/answers/03_mechanics.md
      - "Answers: tutorial 4": tutorials/answers/04_particle_shape.md
      - "Answers: tutorial 5": tutorials/answers/05_friction.md
      - "Answers: tutorial 6": tutorials/answers/06_restitution.md
      - "Answers: tutorial 7": tutorials/answers/07_damping_against_restitution.md
      - "Answers: tutorial 8": tutorials/answers/08_angle_of_repose.md
      - "Answers: tutorial 9": tutorials/answers/09_chute_experiments.md
      - "Answers: tutorial 10": tutorials/answers/10_your_own_contact_law.md
  - API reference: api.md
