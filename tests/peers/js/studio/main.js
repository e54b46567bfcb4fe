// Mounts studio-base's App the way Foxglove Studio's web build does, with in-memory app
// settings and layout storage holding one layout of launch_configs/foxglove (?layout=NAME),
// selected as the current one. The data source comes from the URL (?ds=remote-file&ds.url=...),
// as in Studio's deep links. window.gearboxStudio tells the test how far it got.
"use strict";
window.gearboxStudio = { state: "starting" };
(async () => {
  const params = new URLSearchParams(window.location.search);
  const name = params.get("layout") ?? "vibration";
  const response = await fetch(`layouts/${encodeURIComponent(name)}.json`);
  if (!response.ok) {
    throw new Error(`layout ${name}: HTTP ${response.status}`);
  }
  const layout = {
    id: `gearbox-${name}`,
    name: `gearbox_sim ${name}`,
    permission: "CREATOR_WRITE",
    baseline: { data: await response.json(), savedAt: new Date(0).toISOString() },
    working: undefined,
    syncInfo: undefined,
  };
  class AppConfiguration {
    #values = new Map([
      ["telemetry.telemetryEnabled", false],
      ["telemetry.crashReportingEnabled", false],
    ]);
    get(key) { return this.#values.get(key); }
    async set(key, value) { this.#values.set(key, value); }
    addChangeListener() {}
    removeChangeListener() {}
  }
  class LayoutStorage {
    #layouts = new Map([[layout.id, layout]]);
    async list() { return [...this.#layouts.values()]; }
    async get(_namespace, id) { return this.#layouts.get(id); }
    async put(_namespace, value) { this.#layouts.set(value.id, value); return value; }
    async delete(_namespace, id) { this.#layouts.delete(id); }
    async importLayouts() {}
    async migrateUnnamespacedLayouts() {}
  }
  // Studio keeps the current layout's id in its user profile (localStorage).
  localStorage.setItem("studio.profile-data", JSON.stringify({ currentLayoutId: layout.id }));
  await window.initI18n();
  const app = window.React.createElement(window.App, {
    deepLinks: [window.location.href],
    appConfiguration: new AppConfiguration(),
    dataSources: [new window.RemoteDataSourceFactory()],
    layoutStorage: new LayoutStorage(),
    extensionLoaders: [],
    enableLaunchPreferenceScreen: false,
    enableGlobalCss: true,
  });
  window.ReactDOM.render(app, document.getElementById("root"));
  window.gearboxStudio = { state: "rendered", layout: name };
})().catch((error) => {
  window.gearboxStudio = { state: "failed", error: String((error && error.stack) || error) };
});
