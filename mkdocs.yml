site_name: sag
site_description: >-
  Kinematically-decoupled impedance control for visual servoing and grasping on a quadruped
  manipulator: a MuJoCo reference implementation.
docs_dir: docs
exclude_docs: |
  hooks.py
  __pycache__/

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - search.highlight

hooks:
  - docs/hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Scenarios:
      - scenarios/index.md
      - Schema: scenarios/schema.md
      - Profiles: scenarios/profiles.md
      - Faults and disturbances: scenarios/faults.md
  - Control:
      - The control path: control.md
      - The paper, equation by equation: paper-map.md
      - Sensing and estimation: sensing.md
  - Departures from the paper:
      - departures/index.md
      - Camera-motion feed-forward: departures/camera-feed-forward.md
      - Wrist law in the missions: departures/feature-jacobian.md
      - Search steering: departures/look-at-search.md
      - Front pan: departures/front-pan.md
      - Wrist point while preparing the grasp: departures/prepare-point.md
      - The grasp clear of its support: departures/support-clearance.md
      - Base pitch of eq. 14: departures/base-pitch.md
      - Grasp approach's dip: departures/grasp-dip.md
      - A grasp near the floor: departures/crouch.md
      - Object estimate for the reach: departures/reach-estimate.md
      - End of the open-loop reach: departures/reach-settle.md
      - Payload feed-forward: departures/payload.md
      - Approach circle offset: departures/circle-offset.md
      - The wrist's rate bound: departures/rate-bound.md
      - The base yields to the wrist: departures/yield-to-wrist.md
      - "The target's own motion (a switch)": departures/target-motion.md
      - "The gain near the image's edge (a switch)": departures/edge-gain.md
      - Grasp verification and retries: departures/grasp-verification.md
      - A box taken square onto a face: departures/box-faces.md
      - Re-acquire after a miss: departures/reacquire.md
      - Letting go: departures/let-go.md
      - Swing and foothold laws: departures/swing.md
      - Gains the paper does not give: departures/gains.md
      - Camera latency: departures/camera-latency.md
      - Obstacles and the route around: departures/obstacle-map.md
      - Coupled baseline: departures/coupled-baseline.md
  - Behaviour trees: trees.md
  - Evaluation:
      - evaluation.md
      - Ablation: ablation.md
      - "Ablation: sensing": ablation_sensing.md
  - Performance: performance.md
  - Reproducibility: reproducibility.md
  - API reference: reference/index.md
  - Changelog: changelog.md
