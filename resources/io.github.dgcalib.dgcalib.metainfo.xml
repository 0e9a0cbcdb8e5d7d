<?xml version="1.0" encoding="UTF-8"?>
<!-- AppStream metadata of the desktop application; installed as
     share/metainfo/io.github.dgcalib.dgcalib.metainfo.xml (docs/desktop-integration.md). -->
<component type="desktop-application">
  <id>io.github.dgcalib.dgcalib</id>
  <metadata_license>CC0-1.0</metadata_license>
  <project_license>MIT</project_license>
  <name>dgcalib</name>
  <summary>GPS/IMU system calibration of aerial cameras</summary>
  <description>
    <p>
      dgcalib finds the boresight misalignment between the IMU and the camera of an
      aircraft or drone by comparing, image by image, the camera attitude of the aerial
      triangulation with the GPS/IMU attitude, for every strip and the whole block.
      It checks the GNSS projection centres against those of the triangulation and
      estimates the rest of the system calibration (lever arm, GNSS shifts and drifts,
      camera constant from two flying heights) while saying what a flight cannot determine.
    </p>
    <ul>
      <li>Boresight angles with their precision, per strip and per block, with outlier tests</li>
      <li>Plots of the attitude differences and the projection-centre residuals, linked to the project tree</li>
      <li>Exports of the calibration, a report, the plots and the exterior orientation of the images</li>
    </ul>
  </description>
  <launchable type="desktop-id">io.github.dgcalib.dgcalib.desktop</launchable>
  <url type="homepage">https://github.com/dgcalib/dgcalib</url>
  <developer_name>dgcalib developers</developer_name>
  <categories>
    <category>Science</category>
    <category>Geography</category>
  </categories>
  <keywords>
    <keyword>photogrammetry</keyword>
    <keyword>boresight</keyword>
    <keyword>IMU</keyword>
    <keyword>GNSS</keyword>
  </keywords>
  <screenshots>
    <screenshot type="default">
      <caption>The main window: attitude differences per strip, the project tree and the results</caption>
      <image>https://raw.githubusercontent.com/dgcalib/dgcalib/main/docs/screenshot.png</image>
    </screenshot>
  </screenshots>
  <provides>
    <binary>dgcalib-gui</binary>
    <binary>dgcalib</binary>
    <mediatype>application/x-dgcalib-project</mediatype>
  </provides>
  <content_rating type="oars-1.1"/>
</component>
