# Each plugin is its own target, efio::<name>, linked by the programs that need it.
# Plugins append themselves to EFIO_INSTALLED_PLUGINS so they are exported on install.
set(EFIO_INSTALLED_PLUGINS "" PARENT_SCOPE)
