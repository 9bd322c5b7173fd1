# tests/component/framework: declared here.
