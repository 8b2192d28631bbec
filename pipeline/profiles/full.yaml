# The paper's full settings: nothing over pipeline/params.yaml.
{}
