# components/puma_alter: targets are declared here with hpt_add_library / hpt_add_component.
