<?xml version="1.0" encoding="UTF-8"?>
<!-- The project file of dgcalib (JSON, suffix .dgcal). Installed as
     share/mime/packages/io.github.dgcalib.dgcalib.xml (see docs/desktop-integration.md). -->
<mime-info xmlns="http://www.freedesktop.org/standards/shared-mime-info">
  <mime-type type="application/x-dgcalib-project">
    <comment>dgcalib project</comment>
    <sub-class-of type="application/json"/>
    <generic-icon name="text-x-generic"/>
    <glob pattern="*.dgcal"/>
    <magic priority="60">
      <match type="string" value="&quot;dgcalib_project&quot;" offset="0:256"/>
    </magic>
  </mime-type>
</mime-info>
